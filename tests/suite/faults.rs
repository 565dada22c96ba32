//! Faults: a lost device gives typed errors and never a hang; many threads sharing one `Gpu`
//! get the single-threaded results, with the buffer pool flat after the first round.

use std::sync::mpsc;
use std::sync::{Barrier, Mutex};
use std::time::Duration;

use crate::common::*;
use gpucv::flow::DenseParams;
use gpucv::stereo::{Census, StereoParams};
use gpucv::{Border, Error, Gpu, GpuImage, Gray};

/// Runs `f` on a thread and fails if it takes longer than `limit` (a hang).
fn within<T: Send + 'static>(limit: Duration, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(limit) {
        Ok(v) => v,
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("did not finish within {limit:?}: a hang"),
        Err(mpsc::RecvTimeoutError::Disconnected) => panic!("the checks failed (see above)"),
    }
}

fn lost(r: gpucv::Result<impl Sized>, what: &str) {
    match r {
        Err(Error::DeviceLost(why)) => assert!(why.contains("destroyed"), "{what}: {why}"),
        Err(e) => panic!("{what}: expected DeviceLost, got {e:?}"),
        Ok(_) => panic!("{what}: expected DeviceLost, got a result"),
    }
}

#[test]
fn a_lost_device_gives_typed_errors_and_never_hangs() {
    within(Duration::from_secs(120), || {
        // A device of its own: losing it must not touch the other tests' shared one.
        let gpu = Gpu::new().unwrap();
        let img = GpuImage::<Gray>::from_slice(&gpu, 64, 48, &vec![7.0; 64 * 48]).unwrap();
        assert!(gpu.check_alive().is_ok());
        gpu.device().destroy();
        lost(gpu.check_alive(), "check_alive");
        lost(img.download(&gpu), "download");
        lost(
            GpuImage::<Gray>::from_slice(&gpu, 8, 8, &[0.0; 64]),
            "upload",
        );
        let mut rec = gpu.recorder();
        let blurred = rec.gaussian_blur(&img, 5, 1.0, Border::Reflect101);
        // Recording only encodes; the submission reports the loss.
        if blurred.is_ok() {
            lost(rec.submit(), "submit");
        }
        // The message tells the user what to do.
        let text = Error::DeviceLost("the device was destroyed".into()).to_string();
        assert!(text.contains("Gpu::new"), "{text}");
    });
}

/// One of the soak test's pipelines, on small inputs made from `seed`.
fn pipeline(gpu: &Gpu, kind: usize, inputs: &[Vec<f32>; 2]) -> Vec<f32> {
    let (w, h) = (48, 32);
    let a = GpuImage::<Gray>::from_slice(gpu, w, h, &inputs[0]).unwrap();
    let b = GpuImage::<Gray>::from_slice(gpu, w, h, &inputs[1]).unwrap();
    let mut rec = gpu.recorder();
    let out = match kind {
        0 => {
            let blurred = rec.gaussian_blur(&a, 5, 1.2, Border::Reflect101).unwrap();
            rec.median_blur(&blurred, 3).unwrap()
        }
        1 => rec
            .canny(&a, &gpucv::edges::Canny::new(40.0, 120.0))
            .unwrap(),
        2 => {
            let params = StereoParams {
                num_disparities: 16,
                census: Census::new(5, 5),
                paths: 4,
                ..StereoParams::default()
            };
            rec.stereo_sgm(&a, &b, &params).unwrap()
        }
        _ => {
            let params = DenseParams {
                max_level: 1,
                win_size: 7,
                iters: 3,
                ..DenseParams::default()
            };
            let flow = rec.dense_flow(&a, &b, &params).unwrap();
            rec.to_gray(&flow, gpucv::Luma::Rec601).unwrap()
        }
    };
    rec.submit().unwrap();
    out.download(gpu).unwrap()
}

#[test]
fn four_threads_sharing_one_gpu_get_the_single_threaded_results() {
    const THREADS: usize = 4;
    const KINDS: usize = 4;
    const ROUNDS: usize = 125; // 4 threads x 125 rounds x 4 kinds = 2,000 pipelines
                               // A context of its own: the pool's counts are this test's alone.
    let own = Gpu::new().unwrap();
    let gpu = &own;
    // A textured pair: the right view is the left shifted by 3 pixels.
    let left = random(48 + 3, 32, 1, 11);
    let crop = |dx: usize| -> Vec<f32> {
        (0..32)
            .flat_map(|y| (0..48).map(move |x| (y, x)))
            .map(|(y, x)| left.data[y * 51 + x + dx])
            .collect()
    };
    let inputs = [crop(3), crop(0)];
    let expected: Vec<Vec<f32>> = (0..KINDS).map(|k| pipeline(gpu, k, &inputs)).collect();
    // The pool after one pipeline of each kind in turn: per size class, as many buffers as the
    // kind needing most of that class. With THREADS pipelines at once it can need at most
    // THREADS times that; a leak would grow with the rounds instead.
    let single = gpu.pool_stats().bytes;
    let barrier = Barrier::new(THREADS);
    let after_first = Mutex::new(None);
    let worst = Mutex::new(0u64);
    std::thread::scope(|s| {
        for t in 0..THREADS {
            let (barrier, after_first, worst, expected, inputs) =
                (&barrier, &after_first, &worst, &expected, &inputs);
            s.spawn(move || {
                for round in 0..ROUNDS {
                    // Each thread runs the kinds in its own order, so every kind meets every
                    // other one running at the same time.
                    for i in 0..KINDS {
                        let kind = (i + t) % KINDS;
                        let got = pipeline(gpu, kind, inputs);
                        assert!(
                            got.iter()
                                .zip(&expected[kind])
                                .all(|(a, b)| a.to_bits() == b.to_bits()),
                            "thread {t} round {round}: pipeline {kind} differs from the \
                             single-threaded result"
                        );
                    }
                    barrier.wait();
                    if t == 0 {
                        let bytes = gpu.pool_stats().bytes;
                        if round == 0 {
                            *after_first.lock().unwrap() = Some(bytes);
                        } else {
                            let mut w = worst.lock().unwrap();
                            *w = (*w).max(bytes);
                        }
                    }
                    barrier.wait();
                }
            });
        }
    });
    let first = after_first.into_inner().unwrap().unwrap();
    let worst = worst.into_inner().unwrap();
    println!(
        "pool: {single} bytes single-threaded, {first} after the first round, at most {worst} \
         after later rounds"
    );
    assert!(
        first.max(worst) <= THREADS as u64 * single,
        "the pool outgrew {THREADS} concurrent pipelines: {single} bytes single-threaded, \
         {first} after the first round, up to {worst} later"
    );
    assert_eq!(
        gpu.pool_stats().in_use,
        0,
        "every buffer went back to the pool"
    );
    // Flat from now on: the pipelines run again without a new buffer.
    let before = gpu.pool_stats();
    for (k, want) in expected.iter().enumerate() {
        assert_eq!(&pipeline(gpu, k, &inputs), want);
    }
    assert_eq!(
        gpu.pool_stats().buffers,
        before.buffers,
        "no new buffer after the soak"
    );
}
