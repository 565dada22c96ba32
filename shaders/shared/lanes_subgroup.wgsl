// Lanes of a group of LANES invocations (a power of two, at most the subgroup's size) that
// work on one item together, exchanging values through subgroup shuffles. The group is LANES
// consecutive invocations of one subgroup, counted by subgroup, so the layout holds however
// the device packs invocations into subgroups. Every invocation of the workgroup must call
// these in the same order (uniform control flow). wgpu offers the subgroup built-ins where
// the device was created with `Features::SUBGROUP` (naga needs no `enable` for them).

struct LaneIds {
    @builtin(subgroup_id) subgroup: u32,
    @builtin(subgroup_size) size: u32,
    @builtin(subgroup_invocation_id) invocation: u32,
}

// The invocation's place in the workgroup, lane groups made of consecutive places.
fn lane_slot(ids: LaneIds) -> u32 {
    return ids.subgroup * ids.size + ids.invocation;
}

// `v` of lane (lane + offset) % LANES of the same group.
fn lane_rotate(ids: LaneIds, v: u32, offset: u32) -> u32 {
    let lane = ids.invocation & (LANES - 1u);
    let src = ids.invocation - lane + ((lane + offset) & (LANES - 1u));
    return subgroupShuffle(v, src);
}

// The minimum of `v` over the group's lanes (a butterfly of shuffles).
fn lane_min(ids: LaneIds, v: u32) -> u32 {
    var m = v;
    for (var mask = 1u; mask < LANES; mask <<= 1u) {
        m = min(m, subgroupShuffleXor(m, mask));
    }
    return m;
}
