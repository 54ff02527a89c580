//! Criterion benches of the plain-Rust engine (no Python): the whole build, each of its stages,
//! the geometry it rests on, and batch lookups per mode. After criterion's own report, `cargo
//! bench` prints the medians of this run as a Markdown table, then a stage-by-stage breakdown of
//! one build in wall and CPU time (`cargo bench -- breakdown` for the breakdown alone).
//!
//! Data: a seeded center-out recording at 60 Hz by a person whose reach is limited and
//! asymmetric (the same model as `adr.example`), with a little sensor noise and one tremor burst.

use std::f64::consts::TAU;
use std::fs;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime};

use adr::build::{
    build, checked_speed_bound, map_from_hulls, reach_hulls, split_by_bin, vertex_support,
    Omission, Options, Profile, ReachModel, Samples,
};
use adr::hull::{convex_hull_ccw, P2};
use adr::mapping::Bins;
use adr::radial::Reach;
use adr::table::Lookup;
use criterion::{criterion_group, BenchmarkId, Criterion, Throughput};

const RATE: f64 = 60.0;
const SEED: u64 = 20221;

/// splitmix64: small, seeded, good enough for test signals.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let u = 1.0 - self.uniform(0.0, 1.0);
        (-2.0 * u.ln()).sqrt() * (TAU * self.uniform(0.0, 1.0)).cos()
    }
}

/// Maximum x–y deflection per direction: strong to the right and forward, weak to the left.
fn reach_limit(a: f64) -> f64 {
    0.48 + 0.14 * a.cos() + 0.06 * a.sin() + 0.04 * (2.0 * a).cos()
}

/// `n` samples of center-out reaches (to the edge of reach or part way) alternating with rests,
/// twist in [-0.35, 0.6], noise of 3e-4, and a 1.5 s tremor burst at 12 Hz. Returns (xyz, t).
fn recording(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let (z_lo, z_hi) = (-0.35, 0.6);
    let mut rng = Rng(seed);
    let mut xyz = Vec::with_capacity(3 * n);
    let (mut pos, mut target) = ([0.0f64; 3], [0.0f64; 3]);
    let (mut next_switch, mut reaching) = (0usize, false);
    for i in 0..n {
        if i >= next_switch {
            if reaching {
                target = [0.0; 3];
                next_switch = i + (rng.uniform(0.5, 1.2) * RATE) as usize;
            } else {
                let a = rng.uniform(0.0, TAU);
                let r = rng.uniform(0.3, 1.6).min(1.0) * reach_limit(a);
                target = [r * a.cos(), r * a.sin(), rng.uniform(z_lo, z_hi)];
                next_switch = i + (rng.uniform(1.5, 3.0) * RATE) as usize;
            }
            reaching = !reaching;
        }
        for k in 0..3 {
            pos[k] += 0.12 * (target[k] - pos[k]);
        }
        // The limb cannot pass its reach, whatever the target.
        let (r, limit) = (pos[0].hypot(pos[1]), reach_limit(pos[1].atan2(pos[0])));
        if r > limit {
            pos[0] *= limit / r;
            pos[1] *= limit / r;
        }
        pos[2] = pos[2].clamp(z_lo, z_hi);
        for p in pos {
            xyz.push((p + 3e-4 * rng.normal()).clamp(-1.0, 1.0));
        }
    }
    let burst = (n / 3, (1.5 * RATE) as usize);
    for k in 0..burst.1.min(n.saturating_sub(burst.0)) {
        let w = 0.06 * (TAU * 12.0 * k as f64 / RATE).sin();
        let i = burst.0 + k;
        xyz[3 * i] = (xyz[3 * i] + w).clamp(-1.0, 1.0);
        xyz[3 * i + 1] = (xyz[3 * i + 1] - 0.6 * w).clamp(-1.0, 1.0);
    }
    let t = (0..n).map(|i| i as f64 / RATE).collect();
    (xyz, t)
}

fn unit(angle: f64) -> P2 {
    [angle.cos(), angle.sin()]
}

fn samples(n: usize) -> Samples {
    let (xyz, t) = recording(n, SEED);
    Samples::new(&xyz, 3, Some(&t), RATE).expect("valid recording")
}

/// The whole build at the target size (50k samples, 160×160×5), then across table sizes and sample counts.
fn bench_build(c: &mut Criterion) {
    let o = Options::default();
    let mut g = c.benchmark_group("build");
    for &n in &[5_000usize, 50_000, 500_000] {
        let (xyz, t) = recording(n, SEED);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("samples_new", n), &n, |b, _| {
            b.iter(|| Samples::new(black_box(&xyz), 3, Some(&t), RATE).unwrap())
        });
        let s = Samples::new(&xyz, 3, Some(&t), RATE).unwrap();
        g.bench_with_input(BenchmarkId::new("build_160x160x5", n), &s, |b, s| {
            b.iter(|| build(black_box(s), &o).unwrap())
        });
    }
    let s = samples(50_000);
    // Each reach model at the target size: star and robust hull within 1.5× of the hull.
    for reach in [ReachModel::Hull, ReachModel::RobustHull, ReachModel::Star] {
        let o = Options {
            reach,
            ..Options::default()
        };
        g.throughput(Throughput::Elements(s.len() as u64));
        g.bench_with_input(
            BenchmarkId::new("build_50k_reach", reach.name()),
            &o,
            |b, o| b.iter(|| build(black_box(&s), o).unwrap()),
        );
    }
    for &m in &[40usize, 80, 160, 320, 640] {
        let o = Options {
            resolution: m,
            ..Options::default()
        };
        g.throughput(Throughput::Elements((m * m * o.z_bins) as u64));
        g.bench_with_input(BenchmarkId::new("build_50k_cells", m), &o, |b, o| {
            b.iter(|| build(black_box(&s), o).unwrap())
        });
    }
    g.finish();
}

/// The stages of a 50k-sample build, one by one, and the parts of the profile.
fn bench_stages(c: &mut Criterion) {
    let o = Options::default();
    let s = samples(50_000);
    let om = Omission::new(&s, &o);
    let p = Profile::new(&s, &om, &o).unwrap();

    let mut g = c.benchmark_group("stage");
    g.throughput(Throughput::Elements(s.len() as u64));
    g.bench_function("omission_50k", |b| {
        b.iter(|| Omission::new(black_box(&s), &o))
    });
    g.bench_function("profile_50k", |b| {
        b.iter(|| Profile::new(black_box(&s), &om, &o).unwrap())
    });
    // The profile's stages, each on its own.
    let kept: Vec<usize> = (0..s.len()).filter(|&i| om.kept(i)).collect();
    let bins = Bins {
        count: o.z_bins,
        z_lo: -p.z_reach.0,
        z_hi: p.z_reach.1,
        blend: 0.0,
    };
    let per_bin = split_by_bin(&s, &kept, &bins);
    g.bench_function("profile_part_split_by_bin", |b| {
        b.iter(|| split_by_bin(black_box(&s), &kept, &bins))
    });
    g.bench_function("profile_part_hulls", |b| {
        b.iter(|| reach_hulls(black_box(&per_bin)))
    });
    g.bench_function("profile_part_vertex_support", |b| {
        b.iter(|| vertex_support(black_box(&per_bin), &p.hull, &p.bin_hulls))
    });
    g.bench_function("profile_part_speed_bound", |b| {
        b.iter(|| checked_speed_bound(black_box(&s), &kept))
    });
    for &m in &[40usize, 160, 640] {
        let o = Options {
            resolution: m,
            ..Options::default()
        };
        g.throughput(Throughput::Elements((m * m * o.z_bins) as u64));
        g.bench_with_input(BenchmarkId::new("map_from_hulls", m), &o, |b, o| {
            b.iter(|| map_from_hulls(black_box(p.bin_hulls.clone()), p.z_reach, o, false))
        });
    }
    g.finish();
}

/// Hulls of one bin's worth and of all kept samples; ray distances on the pooled hull.
fn bench_geometry(c: &mut Criterion) {
    let o = Options::default();
    let s = samples(50_000);
    let om = Omission::new(&s, &o);
    let mut kept: Vec<P2> = (0..s.len())
        .filter(|&i| om.kept(i))
        .map(|i| s.xy[i])
        .collect();
    kept.push([0.0, 0.0]);
    let p = Profile::new(&s, &om, &o).unwrap();

    let mut g = c.benchmark_group("geometry");
    for &n in &[10_000usize, kept.len()] {
        let pts = &kept[kept.len() - n..];
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("convex_hull_ccw", n), pts, |b, pts| {
            b.iter(|| convex_hull_ccw(black_box(pts)))
        });
    }
    let reach = Reach::from_hull(&p.hull);
    g.throughput(Throughput::Elements(1));
    g.bench_function("reach_from_hull", |b| {
        b.iter(|| Reach::from_hull(black_box(&p.hull)))
    });
    let dirs: Vec<P2> = (0..1000).map(|k| unit(TAU * k as f64 / 1000.0)).collect();
    g.throughput(Throughput::Elements(dirs.len() as u64));
    g.bench_function("reach_distance_x1000", |b| {
        b.iter(|| {
            dirs.iter()
                .map(|&d| reach.distance(black_box(d)))
                .sum::<f64>()
        })
    });
    g.finish();
}

/// `apply_rows` on 100k samples per lookup mode (160×160×5): a recording (what the runtime
/// sees) and inputs uniform over U (every cell of the table, as the Python bench uses).
fn bench_lookup(c: &mut Criterion) {
    let s = samples(50_000);
    let (recorded, _) = recording(100_000, SEED + 1);
    let mut rng = Rng(SEED + 2);
    let uniform: Vec<f64> = (0..recorded.len())
        .map(|_| rng.uniform(-1.0, 1.0))
        .collect();
    let mut out = vec![0.0; recorded.len()];
    let mut g = c.benchmark_group("lookup");
    g.throughput(Throughput::Elements((recorded.len() / 3) as u64));
    for lookup in [Lookup::Nearest, Lookup::Bilinear, Lookup::Exact] {
        let (_, m) = build(
            &s,
            &Options {
                lookup,
                ..Options::default()
            },
        )
        .unwrap();
        for (name, input) in [("recording", &recorded), ("uniform", &uniform)] {
            g.bench_function(
                BenchmarkId::new(format!("apply_rows_100k_{name}"), lookup.name()),
                |b| b.iter(|| m.apply_rows(black_box(input), 3, &mut out)),
            );
        }
    }
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_build, bench_stages, bench_geometry, bench_lookup
}

/// Where criterion writes its results (its own rule: CRITERION_HOME, else the target folder).
fn results_dir() -> PathBuf {
    if let Some(home) = std::env::var_os("CRITERION_HOME") {
        return PathBuf::from(home);
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .or_else(|| {
            // The bench binary lives in <target>/<profile>/deps/.
            std::env::current_exe()
                .ok()?
                .ancestors()
                .nth(3)
                .map(PathBuf::from)
        });
    target
        .unwrap_or_else(|| PathBuf::from("target"))
        .join("criterion")
}

/// The text after `key` in a JSON file's text, up to the next `,`, `}` or `"`.
fn json_after<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    let rest = &text[text.find(key)? + key.len()..];
    Some(rest[..rest.find([',', '}', '"'])?].trim())
}

/// Medians of every benchmark this run measured (criterion's console line shows the mean), as
/// a Markdown table, with each stage's share of the 50k-sample 160×160×5 build.
fn print_medians(since: SystemTime) {
    let mut rows: Vec<(String, f64, Option<f64>)> = Vec::new();
    let mut stack = vec![results_dir()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let fresh = e
                .metadata()
                .and_then(|m| m.modified())
                .is_ok_and(|t| t >= since);
            if !path.ends_with("new/estimates.json") || !fresh {
                continue;
            }
            let meta = fs::read_to_string(path.with_file_name("benchmark.json"));
            let (Ok(est), Ok(meta)) = (fs::read_to_string(&path), meta) else {
                continue;
            };
            let median = est
                .find("\"median\"")
                .and_then(|i| json_after(&est[i..], "\"point_estimate\":"));
            let (Some(id), Some(Ok(ns))) = (
                json_after(&meta, "\"full_id\":\""),
                median.map(str::parse::<f64>),
            ) else {
                continue;
            };
            let elements = json_after(&meta, "\"Elements\":").and_then(|v| v.parse().ok());
            rows.push((id.to_string(), ns, elements));
        }
    }
    if rows.is_empty() {
        return;
    }
    rows.sort_by(|a, b| a.0.cmp(&b.0));
    let whole = rows
        .iter()
        .find(|r| r.0 == "build/build_160x160x5/50000")
        .map(|r| r.1);
    println!("\n| benchmark | median | per element | elements/s | share of 50k build |");
    println!("| --- | ---: | ---: | ---: | ---: |");
    for (id, ns, elements) in rows {
        let per = elements.map_or(String::new(), |k| format!("{:.2} ns", ns / k));
        let rate = elements.map_or(String::new(), |k| format!("{:.1} M/s", k / ns * 1e3));
        let share = match whole {
            Some(w)
                if id.starts_with("stage/")
                    && !id.contains("map_from_hulls/40")
                    && !id.contains("/640") =>
            {
                format!("{:.0}%", 100.0 * ns / w)
            }
            _ => String::new(),
        };
        println!("| {id} | {} | {per} | {rate} | {share} |", duration(ns));
    }
}

fn duration(ns: f64) -> String {
    match ns {
        x if x >= 1e6 => format!("{:.2} ms", x / 1e6),
        x if x >= 1e3 => format!("{:.1} µs", x / 1e3),
        x => format!("{x:.1} ns"),
    }
}

/// CPU time of the whole process (every thread) in seconds: unlike wall time, it does not grow
/// while other processes hold the cores. None where the clock is not available.
#[cfg(target_os = "linux")]
fn cpu_seconds() -> Option<f64> {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    const CLOCK_PROCESS_CPUTIME_ID: i32 = 2;
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: clock_gettime writes one timespec (two 64-bit fields on 64-bit Linux) through the pointer.
    (unsafe { clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &mut ts) } == 0)
        .then_some(ts.sec as f64 + ts.nsec as f64 * 1e-9)
}

#[cfg(not(target_os = "linux"))]
fn cpu_seconds() -> Option<f64> {
    None
}

/// A stage's start: wall clock and process CPU clock.
#[derive(Clone, Copy)]
struct Mark(Instant, Option<f64>);

impl Mark {
    fn now() -> Self {
        Mark(Instant::now(), cpu_seconds())
    }
}

/// One 50k-sample 160×160×5 build, stage by stage, repeated: each iteration times every stage
/// back to back, so the shares compare figures taken under the same load. The parts of the
/// profile are redone here from public pieces (the profile keeps them private), so they are
/// close to, not exactly, what `Profile::new` spends on each.
fn print_stage_breakdown() {
    let o = Options::default();
    let (xyz, t) = recording(50_000, SEED);
    let s = Samples::new(&xyz, 3, Some(&t), RATE).unwrap();
    let names = [
        "build (whole, for comparison)",
        "Samples::new (validation and copy; before build)",
        "Omission::new",
        "Profile::new",
        "  part: split kept samples into bins",
        "  part: 5 bin hulls + pooled hull",
        "  part: vertex support (two passes over the samples on one grid)",
        "  part: speed bound (speeds + quantile)",
        "  part: polar reach (360 ray distances)",
        "map_from_hulls (5 reaches + 160×160×5 table)",
        "build, reach=\"robust_hull\" (whole)",
        "build, reach=\"star\" (whole)",
    ];
    let robust = Options {
        reach: ReachModel::RobustHull,
        ..Options::default()
    };
    let star = Options {
        reach: ReachModel::Star,
        ..Options::default()
    };
    let mut wall: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut cpu: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let started = Instant::now();
    while wall[0].len() < 20 || (started.elapsed().as_secs_f64() < 4.0 && wall[0].len() < 500) {
        let mut lap = |k: usize, start: Mark| {
            wall[k].push(start.0.elapsed().as_secs_f64());
            if let (Some(a), Some(b)) = (start.1, cpu_seconds()) {
                cpu[k].push(b - a);
            }
        };
        let t0 = Mark::now();
        black_box(build(&s, &o).unwrap());
        lap(0, t0);
        let t0 = Mark::now();
        let s = Samples::new(black_box(&xyz), 3, Some(&t), RATE).unwrap();
        lap(1, t0);
        let t0 = Mark::now();
        let om = Omission::new(&s, &o);
        lap(2, t0);
        let t0 = Mark::now();
        let p = Profile::new(&s, &om, &o).unwrap();
        lap(3, t0);

        let t0 = Mark::now();
        let bins = Bins {
            count: o.z_bins,
            z_lo: -p.z_reach.0,
            z_hi: p.z_reach.1,
            blend: 0.0,
        };
        let kept: Vec<usize> = (0..s.len()).filter(|&i| om.kept(i)).collect();
        let per_bin = split_by_bin(&s, &kept, &bins);
        lap(4, t0);
        let t0 = Mark::now();
        black_box(reach_hulls(&per_bin));
        lap(5, t0);
        let t0 = Mark::now();
        black_box(vertex_support(&per_bin, &p.hull, &p.bin_hulls));
        lap(6, t0);
        let t0 = Mark::now();
        black_box(checked_speed_bound(&s, &kept).ok());
        lap(7, t0);
        let t0 = Mark::now();
        let reach = Reach::from_hull(&p.hull);
        black_box(
            (0..360)
                .map(|k| reach.distance(unit(TAU * k as f64 / 360.0)))
                .sum::<f64>(),
        );
        lap(8, t0);

        let t0 = Mark::now();
        black_box(map_from_hulls(p.bin_hulls.clone(), p.z_reach, &o, false));
        lap(9, t0);
        let t0 = Mark::now();
        black_box(build(&s, &robust).unwrap());
        lap(10, t0);
        let t0 = Mark::now();
        black_box(build(&s, &star).unwrap());
        lap(11, t0);
    }
    let rounds = wall[0].len();
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).map(|x| x * 1e9)
    };
    let wall: Vec<f64> = wall
        .iter_mut()
        .map(|v| median(v).unwrap_or(f64::NAN))
        .collect();
    let cpu: Vec<Option<f64>> = cpu.iter_mut().map(median).collect();
    println!("\nStage breakdown, 50,000 samples, 160×160×5 ({rounds} rounds; medians; CPU counts every thread):\n");
    println!("| stage | wall | CPU | share of build (CPU) |");
    println!("| --- | ---: | ---: | ---: |");
    for (k, name) in names.iter().enumerate() {
        let (c, share) = match (cpu[k], cpu[0]) {
            (Some(c), Some(whole)) => (duration(c), format!("{:.0}%", 100.0 * c / whole)),
            _ => ("—".to_string(), "—".to_string()),
        };
        println!("| {name} | {} | {c} | {share} |", duration(wall[k]));
    }
    // The targets, on CPU time where the clock is there (load from others inflates wall time).
    let pick = |k: usize| cpu[k].unwrap_or(wall[k]);
    let clock = if cpu[0].is_some() { "CPU" } else { "wall" };
    let rows = [
        ("whole build", pick(0), 2e6, "≤ 2 ms".to_string()),
        (
            "omission + profile",
            pick(2) + pick(3),
            0.7e6,
            "≤ 0.7 ms".to_string(),
        ),
        (
            "tables (map_from_hulls)",
            pick(9),
            1e6,
            "≤ 1 ms".to_string(),
        ),
        (
            "robust_hull build ÷ hull build",
            pick(10) / pick(0),
            1.5,
            "≤ 1.5×".to_string(),
        ),
        (
            "star build ÷ hull build",
            pick(11) / pick(0),
            1.5,
            "≤ 1.5×".to_string(),
        ),
    ];
    println!("\nTargets ({clock} medians of the rounds above):\n");
    println!("| measure | measured | target | met |");
    println!("| --- | ---: | ---: | :---: |");
    for (name, value, limit, target) in rows {
        let shown = if limit < 10.0 {
            format!("{value:.2}×")
        } else {
            duration(value)
        };
        let met = if value <= limit { "yes" } else { "**no**" };
        println!("| {name} | {shown} | {target} | {met} |");
    }
}

fn main() {
    let since = SystemTime::now();
    benches();
    Criterion::default().configure_from_args().final_summary();
    print_medians(since);
    // Only under `cargo bench` (not in test mode), and unless a filter leaves the build out.
    let args: Vec<String> = std::env::args().skip(1).collect();
    let filters: Vec<&String> = args.iter().filter(|a| !a.starts_with('-')).collect();
    let wanted = filters.is_empty() || filters.iter().any(|f| "breakdown".contains(f.as_str()));
    if args.iter().any(|a| a == "--bench") && wanted {
        print_stage_breakdown();
    }
}
