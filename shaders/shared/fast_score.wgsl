// FAST-9's corner score (OpenCV's cornerScore<16>) from the 16 differences d = centre - pixel
// of the radius-3 Bresenham circle (clockwise from straight below), as features/orb_fast and
// features/orb_fast_stream compute it: a pixel is a corner when 9 contiguous circle pixels are
// all darker or all brighter by more than the threshold, and its score is then the largest
// threshold for which it still is (the best arc's smallest |d|, less one); 0 otherwise. `V`,
// declared by the importer, is f32 (a pixel) or vec4<f32> (four, one a component).

// The best arc of 9 either way: the largest, over the 16 starts, of the arc's smallest d
// (darker circle) and of its smallest -d (brighter circle). Minima over runs of 2, 4 and 8
// first, so that each arc takes two more.
fn fast_score(d: array<V, 16>, threshold: f32) -> V {
    var lo2: array<V, 16>;
    var hi2: array<V, 16>;
#unroll k 16
    lo2[{k}] = min(d[{k}], d[{(k + 1) % 16}]);
    hi2[{k}] = max(d[{k}], d[{(k + 1) % 16}]);
#end_unroll
    var lo4: array<V, 16>;
    var hi4: array<V, 16>;
#unroll k 16
    lo4[{k}] = min(lo2[{k}], lo2[{(k + 2) % 16}]);
    hi4[{k}] = max(hi2[{k}], hi2[{(k + 2) % 16}]);
#end_unroll
    var dark = V(-1000.0);
    var bright = V(-1000.0);
#unroll k 16
    dark = max(dark, min(min(lo4[{k}], lo4[{(k + 4) % 16}]), d[{(k + 8) % 16}]));
    bright = max(bright, -max(max(hi4[{k}], hi4[{(k + 4) % 16}]), d[{(k + 8) % 16}]));
#end_unroll
    let best = max(dark, bright);
    return select(V(0.0), best - V(1.0), best > V(threshold));
}
