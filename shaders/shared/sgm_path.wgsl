// What the two SGM aggregations share (`stereo/aggregate`, a path line per invocation, and
// `stereo/aggregate_lanes`, a line's disparities across lanes): the matching cost and where a
// path line starts. The importing kernel declares `params` (with width, d_min, num_d and
// invalid_cost) and the right view's census `census_r`.

// The Hamming distance between the left census `cl` at x and the right census at
// x - d_min - d, or `invalid_cost` where that pixel does not exist or d is not searched.
fn cost(x: i32, cl: vec2<u32>, d: u32, row: u32) -> u32 {
    let xr = x - params.d_min - i32(d);
    if (xr < 0 || xr >= i32(params.width) || d >= params.num_d) {
        return params.invalid_cost;
    }
    let h = cl ^ census_r[row + u32(xr)];
    return countOneBits(h.x) + countOneBits(h.y);
}

// The first pixel of path line `line` in direction `dir`, on the edge the direction enters
// the band [y_first, y_last] through: rows for horizontal paths, columns then (for the
// diagonals) the side edge's rows for the others.
fn line_start(line: u32, dir: vec2<i32>, y_first: i32, y_last: i32) -> vec2<i32> {
    let w = i32(params.width);
    if (dir.y == 0) {
        return vec2<i32>(select(w - 1, 0, dir.x > 0), y_first + i32(line));
    }
    if (line < params.width) {
        return vec2<i32>(i32(line), select(y_last, y_first, dir.y > 0));
    }
    let j = i32(line - params.width) + 1;
    return vec2<i32>(select(w - 1, 0, dir.x > 0), select(y_last - j, y_first + j, dir.y > 0));
}
