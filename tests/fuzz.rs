//! Bad input, tried by a machine: every parser a user's file reaches is fed random and mutated
//! real files (a fixed seed, a few seconds in all). Each input must give a result or an error:
//! never a panic, a hang (a watchdog aborts after 20 s on one input), or an allocation larger
//! than the 1 GiB that gpucv's decoders are capped at (a counting allocator sees every one).
//! No GPU is needed: the parsers run on the host.

use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeSet;
use std::panic::AssertUnwindSafe;
use std::path::Path;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Largest allocation a parser may make for one input: the decoders' cap.
const ALLOC_LIMIT: usize = 1 << 30;

struct Counting;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// The parsers run one at a time (the allocation count is process-wide).
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Milliseconds since the epoch of the input now running (0: none), for the watchdog.
static STARTED: AtomicU64 = AtomicU64::new(0);

fn now_ms() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_millis() as u64
}

fn watchdog() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::thread::spawn(|| loop {
            std::thread::sleep(Duration::from_secs(1));
            let t = STARTED.load(Ordering::Relaxed);
            if t != 0 && now_ms() - t > 20_000 {
                eprintln!("a parser ran for more than 20 s on one input: a hang");
                std::process::abort();
            }
        });
    });
}

/// What a campaign saw.
#[derive(Default, Debug)]
struct Tally {
    inputs: usize,
    ok: usize,
    errors: BTreeSet<String>,
}

/// Feeds `inputs` to `parse`: no panic, no hang, no allocation above the limit.
fn campaign(
    name: &str,
    inputs: impl Iterator<Item = Vec<u8>>,
    parse: impl Fn(&[u8]) -> Result<(), String>,
) -> Tally {
    watchdog();
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut tally = Tally::default();
    let start = Instant::now();
    for input in inputs {
        LARGEST.store(0, Ordering::Relaxed);
        STARTED.store(now_ms(), Ordering::Relaxed);
        let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| parse(&input)));
        STARTED.store(0, Ordering::Relaxed);
        let largest = LARGEST.load(Ordering::Relaxed);
        assert!(
            largest <= ALLOC_LIMIT,
            "{name}: one allocation of {largest} bytes for a {}-byte input",
            input.len()
        );
        match outcome {
            Ok(Ok(())) => tally.ok += 1,
            // The kinds of error, without the numbers that vary.
            Ok(Err(e)) => {
                let kind: String = e
                    .chars()
                    .map(|c| if c.is_ascii_digit() { '#' } else { c })
                    .take(80)
                    .collect();
                tally.errors.insert(kind);
            }
            Err(_) => {
                let path = std::env::temp_dir().join(format!("gpucv-fuzz-{name}.bin"));
                let _ = std::fs::write(&path, &input);
                panic!("{name}: a panic on an input (kept at {})", path.display());
            }
        }
        tally.inputs += 1;
    }
    println!(
        "{name}: {} inputs, {} parsed, {} distinct errors, {:.1} s",
        tally.inputs,
        tally.ok,
        tally.errors.len(),
        start.elapsed().as_secs_f64()
    );
    tally
}

/// Interesting bytes and numbers that parsers mishandle.
const BYTES: [u8; 8] = [0, 1, 0x7f, 0x80, 0xfe, 0xff, b'\n', b' '];
const NUMBERS: [&str; 14] = [
    "0",
    "4294967295",
    "2147483647",
    "-1",
    "1e39",
    "-1e39",
    "nan",
    "inf",
    "4294967296",
    "65537",
    "99999999999999999999",
    "0.000000000001",
    "",
    "[",
];

/// One random mutation of `seed`: bit flips, interesting bytes, cut, repeated or inserted
/// runs, and (for text) numbers replaced by extreme ones.
fn mutate(seed: &[u8], rng: &mut StdRng) -> Vec<u8> {
    let mut v = seed.to_vec();
    let rounds = rng.random_range(1..=4);
    for _ in 0..rounds {
        let n = v.len();
        match rng.random_range(0..7) {
            0 if n > 0 => {
                let i = rng.random_range(0..n);
                v[i] ^= 1 << rng.random_range(0..8);
            }
            1 if n > 0 => {
                let i = rng.random_range(0..n);
                v[i] = BYTES[rng.random_range(0..BYTES.len())];
            }
            2 if n > 0 => v.truncate(rng.random_range(0..n)),
            3 if n > 1 => {
                let a = rng.random_range(0..n);
                let b = rng.random_range(a..n.min(a + 64) + 1).min(n);
                let run = v[a..b].to_vec();
                let at = rng.random_range(0..=v.len());
                v.splice(at..at, run);
            }
            4 => {
                let at = rng.random_range(0..=n);
                let junk: Vec<u8> = (0..rng.random_range(1..16)).map(|_| rng.random()).collect();
                v.splice(at..at, junk);
            }
            5 if n > 0 => {
                // A number of a text file (or a header) replaced by an extreme one.
                let digits: Vec<usize> = (0..n).filter(|&i| v[i].is_ascii_digit()).collect();
                if let Some(&i) = digits.get(rng.random_range(0..digits.len().max(1))) {
                    let mut j = i;
                    while j < n && (v[j].is_ascii_digit() || v[j] == b'.') {
                        j += 1;
                    }
                    let with = NUMBERS[rng.random_range(0..NUMBERS.len())].as_bytes();
                    v.splice(i..j, with.iter().copied());
                }
            }
            6 if n > 0 && rng.random_bool(0.5) => {
                // Every number of the first line or two (a text header's width and height)
                // replaced by the same extreme one.
                let with = NUMBERS[rng.random_range(0..3)].as_bytes();
                let head = n.min(24);
                let mut out = Vec::new();
                let mut i = 0;
                while i < head {
                    if v[i].is_ascii_digit() {
                        while i < head && v[i].is_ascii_digit() {
                            i += 1;
                        }
                        out.extend_from_slice(with);
                    } else {
                        out.push(v[i]);
                        i += 1;
                    }
                }
                out.extend_from_slice(&v[head..]);
                v = out;
            }
            _ if n > 0 => {
                // A header field: the first 32 bytes get a large little- or big-endian word.
                let i = rng.random_range(0..n.min(32));
                let word = [0xffu8, 0xff, 0xff, 0x7f];
                for (k, b) in word.iter().enumerate() {
                    if i + k < v.len() {
                        v[i + k] = *b;
                    }
                }
            }
            _ => v.push(rng.random()),
        }
    }
    v
}

/// Mutants of every seed, and random inputs, `per_seed` for each.
fn inputs(seeds: &[Vec<u8>], per_seed: usize, salt: u64) -> impl Iterator<Item = Vec<u8>> + '_ {
    let mut rng = StdRng::seed_from_u64(0x6770_7563_7600 + salt);
    let mut out = seeds.to_vec();
    for s in seeds {
        for _ in 0..per_seed {
            out.push(mutate(s, &mut rng));
        }
    }
    for _ in 0..per_seed {
        let n = rng.random_range(0..256);
        out.push((0..n).map(|_| rng.random()).collect());
    }
    out.into_iter()
}

fn data(path: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .join(path),
    )
    .unwrap()
}

fn text_of(b: &[u8]) -> Result<&str, String> {
    std::str::from_utf8(b).map_err(|_| "not UTF-8".to_string())
}

#[test]
fn image_decoders_never_panic_hang_or_overallocate() {
    // Every format gpucv reads, as real files: OpenCV's encoders, and a PFM and a JPEG.
    let mut seeds: Vec<Vec<u8>> =
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/formats"))
            .unwrap()
            .map(|e| std::fs::read(e.unwrap().path()).unwrap())
            .collect();
    seeds.push(data("camera_128x96.png"));
    let dir = std::env::temp_dir().join("gpucv-fuzz-seeds");
    std::fs::create_dir_all(&dir).unwrap();
    let small = gpucv::io::HostImage::Rgba {
        width: 9,
        height: 7,
        data: (0..63)
            .map(|i| [i as f32, 3.0 * i as f32, 255.0, 255.0])
            .collect(),
    };
    for ext in ["pfm", "jpg"] {
        let p = dir.join(format!("seed.{ext}"));
        gpucv::io::write_image(&p, &small).unwrap();
        seeds.push(std::fs::read(&p).unwrap());
    }
    let tally = campaign("images", inputs(&seeds, 5000, 1), |b| {
        gpucv::io::decode_with_depth(b).map(drop)
    });
    assert!(
        tally.ok >= seeds.len(),
        "the seeds themselves decode: {tally:?}"
    );
    assert!(
        tally.errors.len() >= 10,
        "the mutants reach many errors: {tally:?}"
    );
}

#[test]
fn flow_files_never_panic_hang_or_overallocate() {
    let mut flo = Vec::new();
    flo.extend_from_slice(&202021.25f32.to_le_bytes());
    flo.extend_from_slice(&5i32.to_le_bytes());
    flo.extend_from_slice(&3i32.to_le_bytes());
    for i in 0..15 {
        flo.extend_from_slice(&(i as f32 * 0.5).to_le_bytes());
        flo.extend_from_slice(&(-(i as f32)).to_le_bytes());
    }
    let tally = campaign("flo", inputs(&[flo], 20000, 2), |b| {
        gpucv::flow::parse_flo(b).map(drop)
    });
    assert!(tally.ok >= 1 && tally.errors.len() >= 3, "{tally:?}");
}

#[test]
fn calibration_files_never_panic_hang_or_overallocate() {
    let json = br#"{"K": [[500, 0, 320], [0, 510, 240], [0, 0, 1]], "dist": [0.1, -0.05, 0.001, 0.002, 0.01]}"#.to_vec();
    let flat =
        br#"{"camera_matrix": [500, 0, 320, 0, 510, 240, 0, 0, 1], "D": [0.1, 0, 0, 0]}"#.to_vec();
    let matrix =
        |name: &str, rows: usize, v: &[f64]| {
            format!(
            "{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {}\n   dt: d\n   data: [ {} ]\n",
            v.len() / rows,
            v.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(",\n       ")
        )
        };
    let k = [500.0, 0.0, 320.0, 0.0, 510.0, 240.0, 0.0, 0.0, 1.0];
    let d = [0.1, -0.05, 0.001, 0.002, 0.01];
    let camera_yaml = format!(
        "%YAML:1.0\n---\n{}{}",
        matrix("camera_matrix", 3, &k),
        matrix("distortion_coefficients", 1, &d)
    )
    .into_bytes();
    let rig_yaml = format!(
        "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n{}{}{}{}{}{}",
        matrix("M1", 3, &k),
        matrix("D1", 1, &d),
        matrix("M2", 3, &k),
        matrix("D2", 1, &d),
        matrix("R", 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
        matrix("T", 1, &[-60.0, 0.2, 0.1]),
    )
    .into_bytes();
    let rig_json = br#"{"left": {"K": [[500,0,320],[0,500,240],[0,0,1]]}, "right": {"K": [[500,0,330],[0,500,240],[0,0,1]], "dist": [0.01,0,0,0,0]}, "R": [[1,0,0],[0,1,0],[0,0,1]], "T": [-60, 0, 0], "size": [640, 480]}"#.to_vec();
    let seeds = [json, flat, camera_yaml, rig_yaml, rig_json];
    let cam = campaign("camera", inputs(&seeds, 10000, 3), |b| {
        gpucv::geometry::Camera::parse(text_of(b)?)
            .map(drop)
            .map_err(|e| e.to_string())
    });
    assert!(cam.ok >= 3 && cam.errors.len() >= 5, "{cam:?}");
    let rig = campaign("stereo rig", inputs(&seeds, 10000, 4), |b| {
        gpucv::geometry::StereoRig::parse(text_of(b)?, None)
            .map(drop)
            .map_err(|e| e.to_string())
    });
    assert!(rig.ok >= 2 && rig.errors.len() >= 5, "{rig:?}");
    let middlebury = b"cam0=[994.978 0 311.193; 0 994.978 254.877; 0 0 1]\ncam1=[994.978 0 342.279; 0 994.978 254.877; 0 0 1]\ndoffs=31.086\nbaseline=193.001\nwidth=741\nheight=497\nndisp=270\n".to_vec();
    let mid = campaign("calib.txt", inputs(&[middlebury], 20000, 5), |b| {
        gpucv::stereo::Calibration::parse(text_of(b)?)
            .map(drop)
            .map_err(|e| e.to_string())
    });
    assert!(mid.ok >= 1 && mid.errors.len() >= 2, "{mid:?}");
}

#[test]
fn points_and_kernel_files_never_panic_hang_or_overallocate() {
    let points = b"x,y,score\n10.5,20.25,0.9\n100,3\n  7 , 8 \n\n640,480\n".to_vec();
    let tally = campaign("points", inputs(&[points], 20000, 6), |b| {
        gpucv::flow::parse_points(text_of(b)?)
            .map(drop)
            .map_err(|e| e.to_string())
    });
    assert!(tally.ok >= 1 && tally.errors.len() >= 2, "{tally:?}");
    let kernel = b"# sharpen\n0, -1, 0\n-1 5 -1\n0,-1,0\n".to_vec();
    let tally = campaign("kernel", inputs(&[kernel], 20000, 7), |b| {
        gpucv::Kernel2d::parse(text_of(b)?, '\n')
            .map(drop)
            .map_err(|e| e.to_string())
    });
    assert!(tally.ok >= 1 && tally.errors.len() >= 3, "{tally:?}");
}
