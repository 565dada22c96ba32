// ORB's keypoint candidates of one pyramid level, the CPU shape of features/orb_candidates
// (the same test, the same list): an invocation owns four adjacent columns and BH rows and
// streams the FAST scores down once, each row's six scores (c0 - 1 .. c0 + 4) read once into a
// window of the last three rows, which stays in registers. A corner at least `border` pixels
// from the edges whose score beats all 8 neighbours' is appended as (x, y, FAST score, 0), for
// features/orb_harris. On lavapipe a pixel an invocation costs more in workgroups launched
// than in the test itself.

const BH: i32 = 32;

struct Params {
    width: u32,
    height: u32,
    border: i32,
    capacity: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> score: array<f32>;
// [0]: candidates found (may exceed the capacity); then 4 words a candidate.
@group(0) @binding(2) var<storage, read_write> out: array<atomic<u32>>;

@compute @workgroup_size(16, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = i32(params.width);
    let h = i32(params.height);
    let b = params.border;
    let c0 = 4 * i32(gid.x);
    // Rows y0 .. y1 - 1 of the strip, cut to the rows a candidate may lie on.
    let y0 = max(i32(gid.y) * BH, b);
    let y1 = min(i32(gid.y) * BH + BH, h - b);
    if (c0 + 3 < b || c0 >= w - b || y0 >= y1) {
        return;
    }
    var ring: array<array<f32, 6>, 3>;
    for (var y = y0 - 1; y <= y1; y++) {
        ring[0] = ring[1];
        ring[1] = ring[2];
        let row = u32(y) * params.width;
#unroll t 6
        ring[2][{t}] = score[row + u32(clamp(c0 - 1 + {t}, 0, w - 1))];
#end_unroll
        let r = y - 1;
        if (r < y0) {
            continue;
        }
#unroll j 4
        {
            let s = ring[1][{j + 1}];
            let x = c0 + {j};
            let beats = s > ring[0][{j}] && s > ring[0][{j + 1}] && s > ring[0][{j + 2}]
                && s > ring[1][{j}] && s > ring[1][{j + 2}]
                && s > ring[2][{j}] && s > ring[2][{j + 1}] && s > ring[2][{j + 2}];
            if (s > 0.0 && beats && x >= b && x < w - b) {
                let slot = atomicAdd(&out[0], 1u);
                if (slot < params.capacity) {
                    let at = 1u + 4u * slot;
                    atomicStore(&out[at], u32(x));
                    atomicStore(&out[at + 1u], u32(r));
                    atomicStore(&out[at + 2u], bitcast<u32>(s));
                    atomicStore(&out[at + 3u], 0u);
                }
            }
        }
#end_unroll
    }
}
