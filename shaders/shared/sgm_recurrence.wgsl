// The SGM path recurrence of the CPU shape (`stereo/aggregate`, `stereo/aggregate_choose`), one
// pixel of a line (Hirschmueller 2008):
//   L(p, d) = C(p, d) + min(L(p-r, d), L(p-r, d +- 1) + P1, min_k L(p-r, k) + P2) - min_k L(p-r, k)
// with C the byte costs of `stereo/costs` (16 disparities per vec4). Path costs hold disparity
// d at index d + 1 between two BIG sentinels, so that d - 1 and d + 1 are literals too: every
// loop over disparities is unrolled (`#unroll`) and the arrays stay in registers (a loop the
// driver does not unroll would index them dynamically, which lavapipe runs one lane at a time
// from the stack). Disparities from NUM_D on get BIG, which no minimum picks. At a line's
// first pixel every previous cost is 0, which makes L = C whatever P2 is.
// The importing kernel defines NUM_D (the disparities searched), MAX_D (NUM_D rounded up to 16)
// and declares `costs`.

const BIG: u32 = 0x3fffffffu;
const COST_VEC4S: u32 = MAX_D / 16u;

// The path costs `cur` at the pixel whose costs start at vec4 `at` from those at the previous
// pixel, `prev` (minimum `prev_min`), with `jump` = prev_min + P2; returns their minimum.
fn path_step(
    prev: ptr<function, array<u32, MAX_D + 2>>,
    cur: ptr<function, array<u32, MAX_D + 2>>,
    at: u32,
    p1: u32,
    prev_min: u32,
    jump: u32,
) -> u32 {
    var new_min = BIG;
#unroll g MAX_D / 16
    {
        let c = costs[at + {g}u];
#unroll e 16
        {
            let near = min((*prev)[{16 * g + e}], (*prev)[{16 * g + e + 2}]) + p1;
            let best = min(min((*prev)[{16 * g + e + 1}], near), jump);
            let value = ((c[{e / 4}] >> {e % 4 * 8}u) & 0xffu) + best - prev_min;
            (*cur)[{16 * g + e + 1}] = select(BIG, value, {16 * g + e}u < NUM_D);
            new_min = min(new_min, (*cur)[{16 * g + e + 1}]);
        }
#end_unroll
    }
#end_unroll
    return new_min;
}
