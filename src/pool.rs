//! Buffer pool: GPU buffers are reused by size class and usage instead of being created and
//! destroyed for every operation.
//!
//! Sizes are rounded up to one of eight classes per power of two (at most 12.5% slack), so an
//! image of a given size always lands in the same class and the same buffers come back.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, Weak};

/// Counters of what the pool holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PoolStats {
    /// Buffers the pool has created and not destroyed (in use or free).
    pub buffers: u64,
    /// Bytes of those buffers.
    pub bytes: u64,
    /// Buffers lent out right now.
    pub in_use: u64,
}

type Key = (u64, wgpu::BufferUsages);

#[derive(Default)]
struct State {
    free: HashMap<Key, Vec<wgpu::Buffer>>,
    stats: PoolStats,
}

pub(crate) struct Pool {
    device: wgpu::Device,
    state: Mutex<State>,
    me: Weak<Pool>,
}

/// A buffer lent by the pool; it goes back to the pool when the last handle drops.
pub(crate) struct Lease {
    buffer: Option<wgpu::Buffer>,
    key: Key,
    pool: Weak<Pool>,
}

impl Lease {
    /// Whether this buffer was lent by `pool`.
    pub(crate) fn belongs_to(&self, pool: &Arc<Pool>) -> bool {
        std::ptr::eq(self.pool.as_ptr(), Arc::as_ptr(pool))
    }

    pub(crate) fn buffer(&self) -> &wgpu::Buffer {
        self.buffer
            .as_ref()
            .expect("lease holds its buffer until drop")
    }
}

impl Drop for Lease {
    fn drop(&mut self) {
        if let (Some(buffer), Some(pool)) = (self.buffer.take(), self.pool.upgrade()) {
            let mut st = pool.state.lock().unwrap_or_else(|e| e.into_inner());
            st.stats.in_use -= 1;
            st.free.entry(self.key).or_default().push(buffer);
        }
    }
}

/// Rounds `size` up to its size class (multiple of 256 bytes, eight classes per octave).
pub(crate) fn size_class(size: u64) -> u64 {
    let size = size.max(256).next_multiple_of(256);
    if size <= 2048 {
        return size;
    }
    let octave = 63 - size.leading_zeros() as u64;
    let step = 1u64 << (octave - 3);
    size.next_multiple_of(step)
}

impl Pool {
    pub(crate) fn new(device: wgpu::Device) -> Arc<Pool> {
        Arc::new_cyclic(|me| Pool {
            device,
            state: Mutex::new(State::default()),
            me: me.clone(),
        })
    }

    /// Lends a buffer of at least `size` bytes with exactly `usage`.
    pub(crate) fn get(&self, size: u64, usage: wgpu::BufferUsages, label: &str) -> Arc<Lease> {
        let key = (size_class(size), usage);
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let reused = st.free.get_mut(&key).and_then(Vec::pop);
        let buffer = match reused {
            Some(b) => b,
            None => {
                st.stats.buffers += 1;
                st.stats.bytes += key.0;
                self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: key.0,
                    usage,
                    mapped_at_creation: false,
                })
            }
        };
        st.stats.in_use += 1;
        Arc::new(Lease {
            buffer: Some(buffer),
            key,
            pool: self.me.clone(),
        })
    }

    pub(crate) fn stats(&self) -> PoolStats {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).stats
    }

    /// Destroys every free buffer.
    pub(crate) fn trim(&self) {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let free = std::mem::take(&mut st.free);
        for ((bytes, _), list) in free {
            for b in list {
                st.stats.buffers -= 1;
                st.stats.bytes -= bytes;
                b.destroy();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::size_class;

    #[test]
    fn size_classes_cover_and_bound_slack() {
        for size in [
            1u64,
            255,
            256,
            257,
            2048,
            2049,
            4096,
            5000,
            1 << 20,
            (1 << 20) + 1,
            33_177_600,
        ] {
            let c = size_class(size);
            assert!(c >= size, "{size} -> {c}");
            assert_eq!(c % 256, 0);
            assert!(
                c as f64 <= (size.max(256) as f64) * 1.125 + 256.0,
                "{size} -> {c}"
            );
            assert_eq!(size_class(c), c, "class of a class is itself");
        }
    }
}
