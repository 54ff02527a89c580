//! The reach model of each twist bin: the polygon a bin's map stretches onto the gate (convex
//! hull, robust hull or star), with the pooled fallback for bins too sparse or too flat to have
//! their own. Every model is a counter-clockwise polygon that contains the origin and meets each
//! ray from it once, which is all the map needs to know of it.

use super::samples::Samples;
use crate::hull::{convex_hull_ccw, polygon_area, P2};
use crate::mapping::Bins;
use crate::parallel::map_by_size;
use crate::radial::Reach;
use crate::star::{polar, star_polygon, Visit};

/// Area below which a hull counts as degenerate.
pub const MIN_HULL_AREA: f64 = 1e-6;

/// The kept samples' x–y, one list per twist bin, each starting with the origin (the stick's
/// spring always brings it back to neutral, so neutral is always reachable).
pub fn split_by_bin(s: &Samples, kept: &[usize], bins: &Bins) -> Vec<Vec<P2>> {
    let mut counts = vec![0usize; bins.count];
    let index = bin_indices(s, kept, bins);
    index.iter().for_each(|&b| counts[b as usize] += 1);
    let mut per_bin: Vec<Vec<P2>> = counts.iter().map(|&c| Vec::with_capacity(c + 1)).collect();
    per_bin.iter_mut().for_each(|p| p.push([0.0, 0.0]));
    for (&i, &b) in kept.iter().zip(&index) {
        per_bin[b as usize].push(s.xy[i]);
    }
    per_bin
}

/// The twist bin of each kept sample, as a byte (there are at most MAX_Z_BINS = 256 bins): an
/// eighth of the memory of an index a sample.
fn bin_indices(s: &Samples, kept: &[usize], bins: &Bins) -> Vec<u8> {
    debug_assert!(bins.count <= super::options::MAX_Z_BINS);
    kept.iter().map(|&i| bins.index(s.z[i]) as u8).collect()
}

/// Each bin's hull, and the pooled hull: since the bins partition the kept samples, the hull
/// of the bins' hulls (of their chunks' hulls, in fact).
pub fn reach_hulls(per_bin: &[Vec<P2>]) -> (Vec<Vec<P2>>, Vec<P2>) {
    let jobs = HullJobs::new(per_bin);
    let parts = map_by_size(jobs.len(), |j| jobs.size(j), |j| jobs.run(j));
    jobs.merge(parts)
}

/// Points per job when hulls are split for the cores. Fixed, so the polygons never depend on
/// the machine; a list this long or shorter is one job, as on one core.
const CHUNK: usize = 1 << 18;

/// The convex hulls of some point lists as jobs of at most CHUNK points: a list's hull is the
/// hull of its chunks' hulls.
struct HullJobs<'a> {
    lists: usize,
    chunks: Vec<(usize, &'a [P2])>,
}

impl<'a> HullJobs<'a> {
    fn new(lists: &'a [Vec<P2>]) -> Self {
        let chunks = lists
            .iter()
            .enumerate()
            .flat_map(|(l, points)| points.chunks(CHUNK).map(move |c| (l, c)))
            .collect();
        HullJobs {
            lists: lists.len(),
            chunks,
        }
    }

    fn len(&self) -> usize {
        self.chunks.len()
    }

    fn size(&self, job: usize) -> usize {
        self.chunks[job].1.len()
    }

    fn run(&self, job: usize) -> Vec<P2> {
        convex_hull_ccw(self.chunks[job].1)
    }

    /// One hull per list from the jobs' results (in job order), and the hull of every list
    /// together (from all the chunks' hulls, so it need not wait for the lists'): merges that
    /// are separate jobs for the cores.
    fn merge(&self, parts: Vec<Vec<P2>>) -> (Vec<Vec<P2>>, Vec<P2>) {
        let mut per_list: Vec<Vec<Vec<P2>>> = vec![Vec::new(); self.lists];
        for (&(l, _), hull) in self.chunks.iter().zip(parts) {
            per_list[l].push(hull);
        }
        let points = |l: usize| per_list[l].iter().map(Vec::len).sum::<usize>();
        let all = (0..self.lists).map(points).sum::<usize>();
        // Jobs 0..lists are the lists (a list of one chunk has its hull already), job `lists`
        // the pooled hull.
        let mut hulls = map_by_size(
            self.lists + 1,
            |l| match l {
                l if l == self.lists => all,
                l if per_list[l].len() == 1 => 0,
                l => points(l),
            },
            |l| match l {
                l if l == self.lists => hull_of_hulls(&per_list.concat()),
                l if per_list[l].len() == 1 => per_list[l][0].clone(),
                l => hull_of_hulls(&per_list[l]),
            },
        );
        let pooled = hulls.pop().unwrap_or_default();
        (hulls, pooled)
    }
}

/// The hull of a partition's points, from the hulls of its parts.
fn hull_of_hulls(hulls: &[Vec<P2>]) -> Vec<P2> {
    convex_hull_ccw(&hulls.concat())
}

/// Which polygon models a bin's reach.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReachModel {
    /// The convex hull of the samples and the origin (the paper).
    Hull,
    /// The convex hull of the origin and the samples with enough others near them.
    RobustHull,
    /// A star-shaped polygon around the origin, radius per direction from the samples.
    Star,
}

impl ReachModel {
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "hull" => Ok(ReachModel::Hull),
            "robust_hull" => Ok(ReachModel::RobustHull),
            "star" => Ok(ReachModel::Star),
            _ => Err(format!(
                "reach must be \"hull\", \"robust_hull\" or \"star\", got {name:?}"
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ReachModel::Hull => "hull",
            ReachModel::RobustHull => "robust_hull",
            ReachModel::Star => "star",
        }
    }
}

/// Support a robust-hull vertex needs: this many kept samples (its own included) within
/// VERTEX_SUPPORT_RADIUS of it.
pub const ROBUST_MIN_SUPPORT: usize = 5;
/// The radius support is counted in (the profile's vertex weights use the same).
pub const VERTEX_SUPPORT_RADIUS: f64 = 0.05;

/// How many of `samples` lie within VERTEX_SUPPORT_RADIUS of each target (one pass over the
/// samples).
pub fn support(targets: &[P2], samples: &[P2]) -> Vec<usize> {
    crate::support::support(targets, VERTEX_SUPPORT_RADIUS, &[samples])
}

/// The robust hull: the convex hull of the origin and the samples that have at least
/// ROBUST_MIN_SUPPORT samples within VERTEX_SUPPORT_RADIUS. `points` starts with the origin (not a
/// sample); `hull` is their convex hull.
///
/// Only vertices can need trimming, so the usual case costs one support count of the hull's
/// vertices. Otherwise the supported vertices' hull Q is part of the answer, only points outside
/// Q can still be vertices, and those few are counted at once.
pub fn robust_hull(points: &[P2], hull: &[P2]) -> Vec<P2> {
    let samples = &points[1..];
    let is_origin = |p: &P2| *p == [0.0, 0.0];
    let counts = support(hull, samples);
    let supported = |p: &P2, c: usize| is_origin(p) || c >= ROBUST_MIN_SUPPORT;
    if hull.iter().zip(&counts).all(|(p, &c)| supported(p, c)) {
        return hull.to_vec();
    }
    let mut core: Vec<P2> = hull
        .iter()
        .zip(&counts)
        .filter(|(p, &c)| supported(p, c))
        .map(|(p, _)| *p)
        .collect();
    core.push([0.0, 0.0]);
    let core = convex_hull_ccw(&core);
    let inside = Reach::from_hull(&core);
    let outside: Vec<P2> = samples
        .iter()
        .filter(|p| {
            let r = p[0].hypot(p[1]);
            r > 0.0 && r >= inside.distance([p[0] / r, p[1] / r]) * (1.0 - 1e-12)
        })
        .copied()
        .collect();
    let counts = support(&outside, samples);
    let mut kept: Vec<P2> = outside
        .into_iter()
        .zip(counts)
        .filter(|&(_, c)| c >= ROBUST_MIN_SUPPORT)
        .map(|(p, _)| p)
        .collect();
    kept.extend_from_slice(&core);
    kept.push([0.0, 0.0]);
    convex_hull_ccw(&kept)
}

/// The star model's tracks: every kept sample once as a visit of the pooled track (its
/// `polar` computed once for all tracks), and each bin's kept positions in recording order.
pub struct Tracks {
    pooled: Vec<Visit>,
    bins: Vec<Vec<u32>>,
}

impl Tracks {
    pub fn new(s: &Samples, kept: &[usize], bins: &Bins) -> Self {
        let index = bin_indices(s, kept, bins);
        let mut counts = vec![0usize; bins.count];
        index.iter().for_each(|&b| counts[b as usize] += 1);
        let mut lists: Vec<Vec<u32>> = counts.iter().map(|&c| Vec::with_capacity(c)).collect();
        // Positions fit in u32: a recording of 2³² samples would not fit in memory.
        for (j, &b) in index.iter().enumerate() {
            lists[b as usize].push(j as u32);
        }
        let pooled = kept
            .iter()
            .enumerate()
            .map(|(j, &i)| {
                let p = s.xy[i];
                Visit {
                    p,
                    polar: polar(p),
                    joined: j > 0 && kept[j - 1] + 1 == i,
                }
            })
            .collect();
        Tracks {
            pooled,
            bins: lists,
        }
    }

    /// How many tracks: one a bin, and one more of all kept samples (the last).
    pub fn count(&self) -> usize {
        self.bins.len() + 1
    }

    /// How many samples track `t` visits.
    pub fn size(&self, t: usize) -> usize {
        self.bins.get(t).map_or(self.pooled.len(), Vec::len)
    }

    /// Track `t`'s star polygon.
    pub fn star_polygon(&self, t: usize) -> Vec<P2> {
        match self.bins.get(t) {
            Some(list) => star_polygon((0..list.len()).map(|k| {
                let j = list[k] as usize;
                let visit = self.pooled[j];
                // Kept positions increase with the recording's, so the sample before this one
                // is the visit before it only when it is the kept position before it too.
                let follows = k > 0 && list[k - 1] as usize + 1 == j;
                Visit {
                    joined: visit.joined && follows,
                    ..visit
                }
            })),
            None => star_polygon(self.pooled.iter().copied()),
        }
    }
}

/// The reach polygons of a build: the model's, one per bin and pooled, and the convex hulls
/// beside them (for showing where the model departs from the paper's hull).
#[derive(Clone, Debug, PartialEq)]
pub struct BinReach {
    pub model: ReachModel,
    pub pooled: Vec<P2>,
    /// One polygon per bin; a fallback bin holds a copy of the pooled one.
    pub bins: Vec<Vec<P2>>,
    /// Bins with fewer than `min_bin_samples` samples or a degenerate polygon.
    pub fallback_bins: Vec<usize>,
    /// The convex hulls of the same samples (pooled for fallback bins).
    pub convex_pooled: Vec<P2>,
    pub convex_bins: Vec<Vec<P2>>,
}

/// Each bin's reach polygon under `model`, falling back to the pooled one where the bin has
/// fewer than `min_bin_samples` kept samples or its polygon is degenerate. `per_bin` is
/// `split_by_bin(s, kept, bins)`.
pub fn bin_reach(
    s: &Samples,
    kept: &[usize],
    bins: &Bins,
    per_bin: &[Vec<P2>],
    model: ReachModel,
    min_bin_samples: usize,
) -> BinReach {
    // Within a model the polygons are independent jobs, spread over the cores biggest first.
    let nb = per_bin.len();
    let (convex, convex_pooled, own, pooled) = match model {
        ReachModel::Hull => {
            let (convex, pooled) = reach_hulls(per_bin);
            (convex.clone(), pooled.clone(), convex, pooled)
        }
        ReachModel::RobustHull => {
            let (convex, convex_pooled) = reach_hulls(per_bin);
            let mut all = Vec::with_capacity(kept.len() + 1);
            all.push([0.0, 0.0]);
            all.extend(kept.iter().map(|&i| s.xy[i]));
            // Jobs 0..nb are the bins, job nb the pooled samples.
            let points = |j: usize| if j < nb { &per_bin[j] } else { &all };
            let mut own = map_by_size(
                nb + 1,
                |j| points(j).len(),
                |j| robust_hull(points(j), convex.get(j).unwrap_or(&convex_pooled)),
            );
            let pooled = own.pop().unwrap_or_default();
            (convex, convex_pooled, own, pooled)
        }
        ReachModel::Star => {
            // The convex hulls' jobs and the star polygons (one job a track) do not wait for
            // each other: one list for the cores.
            let tracks = Tracks::new(s, kept, bins);
            let hulls = HullJobs::new(per_bin);
            let nh = hulls.len();
            let size = |j: usize| {
                if j < nh {
                    hulls.size(j)
                } else {
                    tracks.size(j - nh)
                }
            };
            let mut parts = map_by_size(nh + tracks.count(), size, |j| {
                if j < nh {
                    hulls.run(j)
                } else {
                    tracks.star_polygon(j - nh)
                }
            });
            let mut stars = parts.split_off(nh);
            let (convex, convex_pooled) = hulls.merge(parts);
            let pooled = stars.pop().unwrap_or_default();
            (convex, convex_pooled, stars, pooled)
        }
    };

    let mut fallback_bins = Vec::new();
    let mut polys = Vec::with_capacity(per_bin.len());
    let mut convex_bins = Vec::with_capacity(per_bin.len());
    for (b, ((pts, poly), hull)) in per_bin.iter().zip(own).zip(convex).enumerate() {
        // pts starts with the origin, which is not a sample.
        if pts.len() - 1 < min_bin_samples || polygon_area(&poly) < MIN_HULL_AREA {
            fallback_bins.push(b);
            polys.push(pooled.clone());
            convex_bins.push(convex_pooled.clone());
        } else {
            polys.push(poly);
            convex_bins.push(hull);
        }
    }
    BinReach {
        model,
        pooled,
        bins: polys,
        fallback_bins,
        convex_pooled,
        convex_bins,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dense ring of samples of radius 0.5 (a golden-angle spiral out to it), the origin first.
    fn ring(n: usize) -> Vec<P2> {
        let mut pts = vec![[0.0, 0.0]];
        pts.extend((1..n).map(|i| {
            let a = i as f64 * 2.399_963_229_728_653;
            let r = 0.5 * (i as f64 / n as f64).sqrt();
            [r * a.cos(), r * a.sin()]
        }));
        pts
    }

    /// The definition, by brute force: the hull of the origin and every sample with at least
    /// ROBUST_MIN_SUPPORT samples within the radius.
    fn robust_by_brute_force(points: &[P2]) -> Vec<P2> {
        let samples = &points[1..];
        let r2 = VERTEX_SUPPORT_RADIUS * VERTEX_SUPPORT_RADIUS;
        let mut keep = vec![[0.0, 0.0]];
        for p in samples {
            let near = samples
                .iter()
                .filter(|q| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) <= r2)
                .count();
            if near >= ROBUST_MIN_SUPPORT {
                keep.push(*p);
            }
        }
        convex_hull_ccw(&keep)
    }

    fn sorted(mut v: Vec<P2>) -> Vec<P2> {
        v.sort_by(|p, q| p[0].total_cmp(&q[0]).then(p[1].total_cmp(&q[1])));
        v
    }

    #[test]
    fn hulls_in_chunks_are_the_hulls_of_the_whole_lists() {
        // Lists longer than CHUNK are hulled as several jobs and merged; short ones are one.
        let mut next = crate::test_rng::uniform(0x2545_f491_4f6c_dd1d);
        let long: Vec<P2> = (0..CHUNK * 2 + 1000)
            .map(|_| {
                let (a, r) = (std::f64::consts::TAU * next(), 0.7 * next().sqrt());
                [r * a.cos(), 0.5 * r * a.sin()]
            })
            .collect();
        let lists = vec![long, ring(3000)];
        let (hulls, pooled) = reach_hulls(&lists);
        assert_eq!(HullJobs::new(&lists).len(), 4);
        for (hull, list) in hulls.iter().zip(&lists) {
            assert_eq!(sorted(hull.clone()), sorted(convex_hull_ccw(list)));
        }
        assert_eq!(sorted(pooled), sorted(convex_hull_ccw(&lists.concat())));
    }

    #[test]
    fn clean_data_keeps_its_hull() {
        let pts = ring(3000);
        let hull = convex_hull_ccw(&pts);
        assert_eq!(robust_hull(&pts, &hull), hull);
    }

    #[test]
    fn stray_samples_are_trimmed_as_the_definition_says() {
        let mut pts = ring(3000);
        // Two lone spikes, and a tight cluster of 6 far out (enough support to count).
        pts.extend_from_slice(&[[0.9, 0.0], [0.0, -0.8]]);
        pts.extend((0..6).map(|i| [-0.7 + 0.005 * i as f64, 0.1]));
        let hull = convex_hull_ccw(&pts);
        let robust = robust_hull(&pts, &hull);
        assert_eq!(sorted(robust.clone()), sorted(robust_by_brute_force(&pts)));
        assert!(!robust.contains(&[0.9, 0.0]) && !robust.contains(&[0.0, -0.8]));
        assert!(robust.iter().any(|p| p[0] < -0.69));
    }

    #[test]
    fn sparse_data_gives_a_degenerate_robust_hull_not_a_panic() {
        let pts: Vec<P2> = std::iter::once([0.0, 0.0])
            .chain((0..30).map(|i| {
                let a = i as f64 * 0.7;
                [0.6 * a.cos(), 0.6 * a.sin()]
            }))
            .collect();
        let robust = robust_hull(&pts, &convex_hull_ccw(&pts));
        assert!(polygon_area(&robust) < MIN_HULL_AREA);
    }

    /// A track by the definition: the kept samples `in_track` admits, in recording order, each
    /// joined to the visit before when that visit is the sample just before it in the recording.
    fn track_by_definition(
        s: &Samples,
        kept: &[usize],
        in_track: impl Fn(usize) -> bool,
    ) -> Vec<P2> {
        let mut visits = Vec::new();
        let mut before: Option<usize> = None;
        for &i in kept.iter().filter(|&&i| in_track(i)) {
            let p = s.xy[i];
            let joined = before.is_some_and(|b| b + 1 == i);
            visits.push(Visit {
                p,
                polar: polar(p),
                joined,
            });
            before = Some(i);
        }
        star_polygon(visits.into_iter())
    }

    #[test]
    fn each_track_joins_exactly_the_samples_adjacent_in_the_recording() {
        // A jumpy walk that changes bin often, with runs of omitted samples, so that a bin's
        // consecutive visits are often not adjacent samples and joining them would add crossings.
        let mut next = crate::test_rng::uniform(0x5eed_1234_abcd_ef01);
        let n = 20_000;
        let mut xy = Vec::with_capacity(n);
        let mut z = Vec::with_capacity(n);
        let (mut a, mut zz) = (0.0f64, 0.0f64);
        for _ in 0..n {
            a += 0.4 * (next() - 0.3);
            let r = 0.2 + 0.7 * next();
            xy.push([r * a.cos(), r * a.sin()]);
            zz = (zz + 0.6 * (next() - 0.5)).clamp(-1.0, 1.0);
            z.push(zz);
        }
        let s = Samples {
            xy,
            z,
            t: (0..n).map(|i| i as f64).collect(),
            two_axis: false,
        };
        let kept: Vec<usize> = (0..n).filter(|&i| i % 11 > 2 && next() > 0.1).collect();
        let bins = Bins {
            count: 4,
            z_lo: -1.0,
            z_hi: 1.0,
            blend: 0.0,
        };
        let tracks = Tracks::new(&s, &kept, &bins);
        assert_eq!(tracks.count(), bins.count + 1);
        for b in 0..bins.count {
            let want = track_by_definition(&s, &kept, |i| bins.index(s.z[i]) == b);
            assert!(want.len() >= 32);
            assert_eq!(tracks.star_polygon(b), want, "bin {b}");
        }
        let want = track_by_definition(&s, &kept, |_| true);
        assert_eq!(tracks.star_polygon(bins.count), want, "pooled");
        // An empty recording has empty tracks and no polygons.
        let none = Tracks::new(&s, &[], &bins);
        assert!((0..none.count()).all(|t| none.size(t) == 0 && none.star_polygon(t).is_empty()));
    }

    #[test]
    fn reach_model_names_round_trip_and_unknown_names_are_refused() {
        for m in [ReachModel::Hull, ReachModel::RobustHull, ReachModel::Star] {
            assert_eq!(ReachModel::parse(m.name()), Ok(m));
        }
        let err = ReachModel::parse("blob").unwrap_err();
        assert!(err.contains("robust_hull") && err.contains("blob"), "{err}");
    }
}
