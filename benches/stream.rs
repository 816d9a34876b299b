//! A STREAM-style memory-bandwidth benchmark: the roofline of the step.
//!
//! ```text
//! cargo bench --bench stream                      # 2^26 doubles per array (512 MiB), 10 repeats
//! SHATTER_STREAM_LEN=4194304 SHATTER_STREAM_REPEATS=20 cargo bench --bench stream   # 3 x 32 MiB
//! ```
//!
//! The four kernels of McCalpin's STREAM over three arrays of `f64`, each
//! far larger than the caches: copy `c = a`, scale `b = s c`, add
//! `c = a + b`, triad `a = b + s c` (3 x 512 MiB by default: this VM
//! reports a 480 MiB L3). Bytes are counted as STREAM counts
//! them (16, 16, 24 and 24 bytes per element: the reads and the writes,
//! not the read a write-allocate adds), and each figure is the best of the
//! repeats, on one thread and on `SHATTER_STREAM_THREADS` (default 2)
//! threads, each thread over its own contiguous share, first touched by the
//! thread that streams it. Prints a table and one JSON line; the arrays are
//! checked against the closed-form result at the end (exit status 1 if they
//! differ).
//!
//! On a shared machine a whole pass (tens of milliseconds) is often cut by
//! the scheduler, so each thread also times its pass in chunks of
//! [`CHUNK`] elements (far larger than the caches in all, each chunk a
//! fraction of a time slice): the median chunk rate is the bandwidth while
//! the thread holds its core (`chunk GB/s`, summed over the threads, which
//! overstates the two-thread figure when the threads did not run at the
//! same time). The whole-pass figure is the one to quote on a quiet machine.

use std::hint::black_box;
use std::time::Instant;

const SCALAR: f64 = 3.0;

/// Elements per timed chunk (4 MiB of each array).
const CHUNK: usize = 1 << 19;

/// The four kernels, in STREAM's order.
const KERNELS: [(&str, usize); 4] = [("copy", 16), ("scale", 16), ("add", 24), ("triad", 24)];

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// One pass of kernel `k` over the slices (all of one length).
fn pass(k: usize, a: &mut [f64], b: &mut [f64], c: &mut [f64]) {
    match k {
        0 => c.copy_from_slice(a),
        1 => {
            for (b, &c) in b.iter_mut().zip(c.iter()) {
                *b = SCALAR * c;
            }
        }
        2 => {
            for ((c, &a), &b) in c.iter_mut().zip(a.iter()).zip(b.iter()) {
                *c = a + b;
            }
        }
        _ => {
            for ((a, &b), &c) in a.iter_mut().zip(b.iter()).zip(c.iter()) {
                *a = b + SCALAR * c;
            }
        }
    }
}

/// [`pass`] in chunks of [`CHUNK`] elements; the seconds of each chunk.
fn timed_pass(k: usize, a: &mut [f64], b: &mut [f64], c: &mut [f64]) -> Vec<f64> {
    let mut times = Vec::with_capacity(a.len() / CHUNK + 1);
    for ((a, b), c) in a.chunks_mut(CHUNK).zip(b.chunks_mut(CHUNK)).zip(c.chunks_mut(CHUNK)) {
        let t0 = Instant::now();
        pass(k, a, b, c);
        times.push(t0.elapsed().as_secs_f64() * (CHUNK as f64 / a.len() as f64));
    }
    times
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Best seconds of each kernel over `repeats` rounds, `threads` threads
/// each streaming its own share of the three arrays; the sum over the
/// threads of the median chunk time per element \[s\] (the inverse of the
/// chunk rates' sum); and the largest error against the closed form.
fn measure(len: usize, threads: usize, repeats: usize) -> ([f64; 4], [f64; 4], f64) {
    let mut a = Vec::<f64>::with_capacity(len);
    let mut b = Vec::<f64>::with_capacity(len);
    let mut c = Vec::<f64>::with_capacity(len);
    // First touch by the thread that streams each share (its pages then
    // sit near that thread's core where the machine has such a thing).
    let share = len.div_ceil(threads);
    {
        let (sa, sb, sc) = (a.spare_capacity_mut(), b.spare_capacity_mut(), c.spare_capacity_mut());
        std::thread::scope(|s| {
            for ((ca, cb), cc) in sa.chunks_mut(share).zip(sb.chunks_mut(share)).zip(sc.chunks_mut(share)) {
                s.spawn(move || {
                    for x in ca.iter_mut() {
                        x.write(1.0);
                    }
                    for x in cb.iter_mut() {
                        x.write(2.0);
                    }
                    for x in cc.iter_mut() {
                        x.write(0.0);
                    }
                });
            }
        });
    }
    // SAFETY: every element was written above (the chunks cover 0..len).
    unsafe {
        a.set_len(len);
        b.set_len(len);
        c.set_len(len);
    }
    let mut best = [f64::INFINITY; 4];
    // Per kernel and thread, the chunk times of all repeats.
    let mut chunks = vec![vec![Vec::<f64>::new(); threads]; 4];
    for _ in 0..repeats {
        for (k, best) in best.iter_mut().enumerate() {
            let t0 = Instant::now();
            let times: Vec<Vec<f64>> = std::thread::scope(|s| {
                let handles: Vec<_> = a
                    .chunks_mut(share)
                    .zip(b.chunks_mut(share))
                    .zip(c.chunks_mut(share))
                    .map(|((ca, cb), cc)| s.spawn(move || timed_pass(k, ca, cb, cc)))
                    .collect();
                handles.into_iter().map(|h| h.join().expect("stream thread")).collect()
            });
            *best = best.min(t0.elapsed().as_secs_f64());
            for (all, t) in chunks[k].iter_mut().zip(times) {
                all.extend(t);
            }
            black_box((&a, &b, &c));
        }
    }
    // Seconds per element at the summed median chunk rates of the threads.
    let mut per_element = [0.0; 4];
    for (k, p) in per_element.iter_mut().enumerate() {
        let rate: f64 = chunks[k].iter_mut().map(|t| CHUNK as f64 / median(t)).sum();
        *p = 1.0 / rate;
    }
    // The closed form of `repeats` rounds from a = 1, b = 2, c = 0.
    let (mut ea, mut eb, mut ec) = (1.0f64, 2.0f64, 0.0f64);
    for _ in 0..repeats {
        ec = ea;
        eb = SCALAR * ec;
        ec = ea + eb;
        ea = eb + SCALAR * ec;
    }
    let err = a.iter().map(|x| (x - ea).abs()).fold(0.0, f64::max)
        + b.iter().map(|x| (x - eb).abs()).fold(0.0, f64::max)
        + c.iter().map(|x| (x - ec).abs()).fold(0.0, f64::max);
    (best, per_element, err)
}

fn main() {
    let len = env_usize("SHATTER_STREAM_LEN", 1 << 26);
    let repeats = env_usize("SHATTER_STREAM_REPEATS", 10).max(1);
    let many = env_usize("SHATTER_STREAM_THREADS", 2).max(1);
    println!(
        "STREAM-style bandwidth: 3 arrays of {len} f64 ({:.0} MiB each), best of {repeats}",
        (len * 8) as f64 / (1 << 20) as f64
    );
    println!("{:<8} {:>8} {:>12} {:>12} {:>12}", "kernel", "threads", "best [s]", "GB/s", "chunk GB/s");
    let mut json = Vec::new();
    let mut failed = false;
    for threads in if many == 1 { vec![1] } else { vec![1, many] } {
        let (best, per_element, err) = measure(len, threads, repeats);
        if err != 0.0 {
            eprintln!("stream: {threads} thread(s): arrays differ from the closed form by {err}");
            failed = true;
        }
        for (k, &(name, bytes)) in KERNELS.iter().enumerate() {
            let gbs = (bytes * len) as f64 / best[k] / 1e9;
            let chunk = bytes as f64 / per_element[k] / 1e9;
            println!("{name:<8} {threads:>8} {:>12.5} {gbs:>12.2} {chunk:>12.2}", best[k]);
            json.push(format!("\"{name}_{threads}t_gb_s\":{gbs:.3},\"{name}_{threads}t_chunk_gb_s\":{chunk:.3}"));
        }
    }
    println!("{{\"len\":{len},\"repeats\":{repeats},{}}}", json.join(","));
    if failed {
        std::process::exit(1);
    }
}
