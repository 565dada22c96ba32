// Canny, first pass: Sobel derivatives of aperture 2R+1 (replicated border, as cv2.Canny;
// aperture 7 scaled by 1/16 and rounded half to even, as OpenCV does), the gradient
// magnitude (L1 |dx| + |dy| or L2 dx^2 + dy^2, integers as OpenCV computes them for 8-bit
// input), non-maximum suppression along the quantised gradient direction, and the
// double threshold. Magnitudes outside the image count as 0, as in OpenCV.
//
// The input is taken as 8-bit: rounded and saturated to 0..255, as cv2 converts it.
//
// Writes, per pixel, a state byte: 0 (not an edge), 1 (candidate: above `low` and a local
// maximum) or 2 (strong: also above `high`), four pixels of a row to a word (`words` words a
// row, the columns past the width 0); and for candidates parent = the pixel's own id, the
// start of the union-find forest that the hysteresis passes link (or the candidate it links
// to inside the block, see the end). A pixel's id is y * 4 words + x, so that its state byte
// is byte id & 3 of word id >> 2. Nothing else is written: the later passes read parent only
// where the state says candidate.
//
// An invocation owns a block of QW x BH pixels and needs no workgroup memory: it streams the
// block's input rows down once, filters each horizontally (the smoothing and the difference
// kernel), combines the last N of them vertically into a row of the gradient (the block's
// columns and one more each side), and suppresses the middle one of the last three gradient
// rows. The windows are indexed by constants only, so they stay in registers. Adjacent
// invocations own adjacent blocks of a row, so their reads are coalesced (three vec4s a row
// where rows are 16-byte aligned). BH is 16 on CPU adapters (fewer rows read twice, fewer
// links left to canny_link) and 2 on GPUs (259,200 invocations at 1080p).
#import border

struct Params {
    width: u32,
    height: u32,
    low: i32,
    high: i32,
    l2: u32,
    words: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// The grey input, four pixels an element.
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> state: array<u32>;
// Written only (the hysteresis passes link it), so not atomic here.
@group(0) @binding(3) var<storage, read_write> parent: array<u32>;

// Output block: QW columns (one state word), BH rows (specialised: BH).
const QW: u32 = 4u;
// Gradient block: the output block and a ring of one pixel.
const MW: u32 = QW + 2u;
const MH: u32 = BH + 2u;
// Input window: the gradient block and R more on each side.
const N: u32 = 2u * u32(R) + 1u;
const IW: u32 = MW + 2u * u32(R);
const IH: u32 = MH + 2u * u32(R);

// tan(22.5 deg) in 15-bit fixed point, OpenCV's TG22.
const CANNY_SHIFT: u32 = 15u;
const TG22: i32 = 13573;

// OpenCV's 1D Sobel kernels (binomial smoothing and its difference), by aperture radius, as
// selects rather than a table: constants once the loops are unrolled, cheap where they are not.
// Aperture 3 does not use them (written out below).
fn smooth_tap(i: u32) -> f32 {
    // Symmetric: the distance from the centre picks the tap.
    let d = abs(i32(i) - R);
    if (R == 1) {
        return select(1.0, 2.0, d == 0);
    }
    if (R == 2) {
        return select(select(1.0, 4.0, d == 1), 6.0, d == 0);
    }
    return select(select(select(1.0, 6.0, d == 2), 15.0, d == 1), 20.0, d == 0);
}

fn diff_tap(i: u32) -> f32 {
    // Antisymmetric: negative before the centre.
    let t = i32(i) - R;
    let d = abs(t);
    var m = 0.0;
    if (R == 1) {
        m = select(0.0, 1.0, d == 1);
    } else if (R == 2) {
        m = select(select(0.0, 2.0, d == 1), 1.0, d == 2);
    } else {
        m = select(select(select(0.0, 5.0, d == 1), 4.0, d == 2), 1.0, d == 3);
    }
    return select(m, -m, t < 0);
}

@compute @workgroup_size(16, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let w = i32(p.width);
    let h = i32(p.height);
    let bx = i32(gid.x * QW);
    let by = i32(gid.y * BH);
    if (bx >= w || by >= h) {
        return;
    }
    let ix0 = bx - 1 - R;
    let iy0 = by - 1 - R;
    // Rows that start on 16-byte boundaries are read as the three vec4s around the block's
    // four columns (enough for R <= 3), with the replicated border picked per column.
    let quads = (p.width & 3u) == 0u;
    let words = i32(p.words);
    let k = i32(gid.x);
    // The rows stream through two windows, indexed only by constants (so that they stay in
    // registers): the last N rows filtered horizontally (smoothing hs, difference hd, at
    // the MW gradient columns), and the last three rows of the gradient (magnitude, dx, dy).
    var whs: array<array<f32, MW>, N>;
    var whd: array<array<f32, MW>, N>;
    var wmag: array<array<i32, MW>, 3>;
    var wdx: array<array<i32, MW>, 3>;
    var wdy: array<array<i32, MW>, 3>;
    // The state word of the output row before this one (in this block).
    var above = 0u;
    for (var r = 0u; r < IH; r++) {
        let y = clamp(iy0 + i32(r), 0, h - 1);
        var v: array<f32, IW>;
        if (quads) {
            let q0 = u32(y) * p.words;
            let a = src[q0 + u32(max(k - 1, 0))];
            let b = src[q0 + u32(k)];
            let e = src[q0 + u32(min(k + 1, words - 1))];
            let twelve = array<f32, 12>(a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w, e.x, e.y, e.z, e.w);
            for (var c = 0u; c < IW; c++) {
                // Column ix0 + c is element c + 3 - R of the twelve (bx - 4 is element 0).
                let x = ix0 + i32(c);
                var t = twelve[c + 3u - u32(R)];
                if (x < 0) {
                    t = b.x;
                } else if (x >= w) {
                    t = b.w;
                }
                v[c] = round(clamp(t, 0.0, 255.0));
            }
        } else {
            let row = u32(y) * p.width;
            for (var c = 0u; c < IW; c++) {
                let x = u32(clamp(ix0 + i32(c), 0, w - 1));
                v[c] = round(clamp(src[(row + x) >> 2u][(row + x) & 3u], 0.0, 255.0));
            }
        }
        for (var j = 0u; j + 1u < N; j++) {
            whs[j] = whs[j + 1u];
            whd[j] = whd[j + 1u];
        }
        if (R == 1) {
            // Aperture 3, the default, written out: a fifth faster on lavapipe than the loop.
            whs[N - 1u][0] = v[0] + 2.0 * v[1] + v[2];
            whs[N - 1u][1] = v[1] + 2.0 * v[2] + v[3];
            whs[N - 1u][2] = v[2] + 2.0 * v[3] + v[4];
            whs[N - 1u][3] = v[3] + 2.0 * v[4] + v[5];
            whs[N - 1u][4] = v[4] + 2.0 * v[5] + v[6];
            whs[N - 1u][5] = v[5] + 2.0 * v[6] + v[7];
            whd[N - 1u][0] = v[2] - v[0];
            whd[N - 1u][1] = v[3] - v[1];
            whd[N - 1u][2] = v[4] - v[2];
            whd[N - 1u][3] = v[5] - v[3];
            whd[N - 1u][4] = v[6] - v[4];
            whd[N - 1u][5] = v[7] - v[5];
        } else {
        for (var c = 0u; c < MW; c++) {
            // Zero taps skipped and unit taps folded: the taps are constants once unrolled.
            var s = smooth_tap(0u) * v[c];
            var d = diff_tap(0u) * v[c];
            for (var t = 1u; t < N; t++) {
                s += smooth_tap(t) * v[c + t];
                if (diff_tap(t) != 0.0) {
                    d += diff_tap(t) * v[c + t];
                }
            }
            whs[N - 1u][c] = s;
            whd[N - 1u][c] = d;
        }
        }
        if (r + 1u < N) {
            continue;
        }
        // Gradient row gy of the block's ring, from the window.
        let gy = by - 1 + i32(r + 1u - N);
        for (var j = 0u; j < 2u; j++) {
            wmag[j] = wmag[j + 1u];
            wdx[j] = wdx[j + 1u];
            wdy[j] = wdy[j + 1u];
        }
        for (var c = 0u; c < MW; c++) {
            let x = bx - 1 + i32(c);
            var sx = 0.0;
            var sy = 0.0;
            if (R == 1) {
                sx = whd[0][c] + 2.0 * whd[1][c] + whd[2][c];
                sy = whs[2][c] - whs[0][c];
            } else {
            sx = smooth_tap(0u) * whd[0][c];
            sy = diff_tap(0u) * whs[0][c];
            for (var j = 1u; j < N; j++) {
                sx += smooth_tap(j) * whd[j][c];
                if (diff_tap(j) != 0.0) {
                    sy += diff_tap(j) * whs[j][c];
                }
            }
            }
            // Exact: integer pixels and integer taps stay below 2^24 (7x7: 326400); the
            // 1/16 of aperture 7 is exact too, and round() is half to even as OpenCV's.
            if (R == 3) {
                sx = round(sx * (1.0 / 16.0));
                sy = round(sy * (1.0 / 16.0));
            }
            let ix = exact_int(sx);
            let iy = exact_int(sy);
            var m = abs(ix) + abs(iy);
            if (p.l2 != 0u) {
                m = ix * ix + iy * iy;
            }
            let inside = x >= 0 && x < w && gy >= 0 && gy < h;
            wmag[2][c] = select(0, m, inside);
            wdx[2][c] = ix;
            wdy[2][c] = iy;
        }
        if (r < N + 1u) {
            continue;
        }
        // Output row py: the middle row of the gradient window.
        let py = gy - 1;
        if (py >= h) {
            break;
        }
        var word = 0u;
        for (var c = 1u; c <= QW; c++) {
            let px = bx - 1 + i32(c);
            let m = wmag[1][c];
            var cls = 0u;
            if (m > p.low) {
                let xs = wdx[1][c];
                let ys = wdy[1][c];
                let ax = abs(xs);
                let ay = abs(ys) << CANNY_SHIFT;
                let tg22x = ax * TG22;
                let tg67x = tg22x + (ax << (CANNY_SHIFT + 1u));
                var maximum = false;
                if (ay < tg22x) {
                    // Horizontal gradient: the later neighbour may be equal, as OpenCV.
                    maximum = m > wmag[1][c - 1u] && m >= wmag[1][c + 1u];
                } else if (ay > tg67x) {
                    maximum = m > wmag[0][c] && m >= wmag[2][c];
                } else if ((xs ^ ys) < 0) {
                    // Diagonal: along the gradient, whose signs pick the diagonal.
                    maximum = m > wmag[0][c + 1u] && m > wmag[2][c - 1u];
                } else {
                    maximum = m > wmag[0][c - 1u] && m > wmag[2][c + 1u];
                }
                if (maximum) {
                    cls = select(1u, 2u, m > p.high);
                }
            }
            if (px < w && cls != 0u) {
                let id = u32(py) * 4u * p.words + u32(px);
                // The first link of the raster scan's (see canny_link), made here when it
                // stays inside this block: the pixel above, else the one to the left, else
                // the one above left. canny_link makes every other link.
                // A link between two strong pixels is never made (canny_link says why).
                var to = id;
                if (py > by) {
                    let stride = 4u * p.words;
                    let up = (above >> (8u * (c - 1u))) & 3u;
                    let left = select(0u, (word >> (8u * (c - 2u))) & 3u, c > 1u);
                    let up_left = select(0u, (above >> (8u * (c - 2u))) & 3u, c > 1u);
                    var other = 0u;
                    if (up != 0u) {
                        other = up;
                        to = id - stride;
                    } else if (left != 0u) {
                        other = left;
                        to = id - 1u;
                    } else if (up_left != 0u) {
                        other = up_left;
                        to = id - stride - 1u;
                    }
                    if (cls == 2u && other == 2u) {
                        to = id;
                    }
                }
                parent[id] = to;
                word |= cls << (8u * (c - 1u));
            }
        }
        state[u32(py) * p.words + gid.x] = word;
        above = word;
    }
}
