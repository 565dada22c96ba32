// What the two SGM aggregations share (`stereo/aggregate`, a path line per invocation, and
// `stereo/aggregate_lanes`, a line's disparities across lanes): where a path line starts. The
// importing kernel declares `params` (with width).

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
