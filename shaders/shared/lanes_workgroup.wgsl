// Lanes of a group of LANES invocations (a power of two) that work on one item together,
// exchanging values through workgroup memory: the fallback of `lanes_subgroup` for devices
// without subgroup operations, with the same functions. The importing kernel's workgroup has
// LANE_SLOTS invocations. Every invocation of the workgroup must call these in the same order
// (uniform control flow): each call is a barrier.

struct LaneIds {
    @builtin(local_invocation_index) index: u32,
}

var<workgroup> lane_exchange: array<u32, LANE_SLOTS>;

fn lane_slot(ids: LaneIds) -> u32 {
    return ids.index;
}

fn lane_rotate(ids: LaneIds, v: u32, offset: u32) -> u32 {
    let lane = ids.index & (LANES - 1u);
    workgroupBarrier();
    lane_exchange[ids.index] = v;
    workgroupBarrier();
    return lane_exchange[ids.index - lane + ((lane + offset) & (LANES - 1u))];
}

fn lane_min(ids: LaneIds, v: u32) -> u32 {
    let base = ids.index - (ids.index & (LANES - 1u));
    workgroupBarrier();
    lane_exchange[ids.index] = v;
    workgroupBarrier();
    var m = v;
    for (var i = 0u; i < LANES; i++) {
        m = min(m, lane_exchange[base + i]);
    }
    return m;
}
