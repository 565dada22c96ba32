// The K best (distance, train index) pairs of a query, nearest first and equal distances by
// train index, as cv2.BFMatcher orders them. K and NORM are specialisations; indices in
// literals only (the arrays stay in registers).

// The distance of an empty slot: above any real one.
const MATCH_NONE: f32 = 3.0e38;

struct Rank {
    d: array<f32, K>,
    i: array<i32, K>,
}

fn rank_empty() -> Rank {
    var r: Rank;
#unroll k K
    r.d[{k}] = MATCH_NONE;
    r.i[{k}] = -1;
#end_unroll
    return r;
}

// Inserts (d, i) where it belongs; the K + 1-th falls off. Each slot takes the smaller of what
// it holds and what is carried, in (distance, index) order, and carries the other on.
fn rank_insert(r: ptr<function, Rank>, d: f32, i: i32) {
    if (d >= (*r).d[K - 1u] && !(d == (*r).d[K - 1u] && i < (*r).i[K - 1u])) {
        return;
    }
    var cd = d;
    var ci = i;
#unroll k K
    {
        let od = (*r).d[{k}];
        let oi = (*r).i[{k}];
        if (cd < od || (cd == od && ci < oi)) {
            (*r).d[{k}] = cd;
            (*r).i[{k}] = ci;
            cd = od;
            ci = oi;
        }
    }
#end_unroll
}

// A slot (distance d, train index i) as written out: with `last`, the distance as OpenCV
// reports it (L2's square root).
fn rank_slot(d: f32, i: i32, last: bool) -> vec2<f32> {
    var out = d;
    if (last && NORM == 1u && i >= 0) {
        out = sqrt(d);
    }
    return vec2<f32>(out, f32(i));
}
