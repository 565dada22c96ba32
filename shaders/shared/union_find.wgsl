// A union-find forest over pixels in a storage buffer `parent` (array<atomic<u32>>), for
// connected components on the GPU (Playne and Hawick's lock-free union): every root is its
// own parent and a union always hangs the larger root under the smaller one, so concurrent
// unions from any number of invocations leave one tree per component.

const UF_NONE: u32 = 0xffffffffu;

// The root of i's tree.
fn uf_find(i: u32) -> u32 {
    var r = i;
    var p = atomicLoad(&parent[r]);
    while (p != r) {
        r = p;
        p = atomicLoad(&parent[r]);
    }
    return r;
}

// Joins the trees of a and b.
fn uf_union(a0: u32, b0: u32) {
    var a = uf_find(a0);
    var b = uf_find(b0);
    loop {
        if (a == b) {
            return;
        }
        if (a < b) {
            let t = a;
            a = b;
            b = t;
        }
        // a > b: hang a under b, unless another union moved a first.
        let old = atomicMin(&parent[a], b);
        if (old == a) {
            return;
        }
        a = uf_find(old);
        b = uf_find(b);
    }
}
