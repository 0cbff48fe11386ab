//! The reusable neighbour search: validate and wrap positions, build the chosen
//! structure, collect the pairs. Every buffer is kept between calls, so a simulator can
//! rebuild every step without allocating once the buffers have reached their peak size
//! (the k-d tree is the exception: kiddo builds a fresh tree each time).

use crate::cells::CellList;
use crate::error::{Error, Result};
use crate::kdtree::KdSearch;
use crate::pairs::PairList;
use crate::periodic::Periodic;

pub use shared::scene::NeighbourMethod as Method;

/// Below this many particles the work is split over rayon threads no further (the
/// output is the same either way).
const PARALLEL_MIN_PARTICLES: usize = 8192;

/// A periodic neighbour search for a fixed box and cutoff, reused across steps.
#[derive(Debug)]
pub struct NeighbourSearch {
    periodic: Periodic,
    cutoff: f64,
    requested: Method,
    method: Method,
    x: Vec<f64>,
    y: Vec<f64>,
    wrapped: usize,
    cells: CellList,
    kd: Option<KdSearch>,
    pairs: PairList,
}

impl NeighbourSearch {
    /// A search in `periodic` for pairs closer than `cutoff`, with buffers for
    /// `capacity` particles (more are accepted; the buffers then grow once).
    ///
    /// Errors: the cutoff is not finite and positive, or not below half the box side.
    pub fn new(periodic: Periodic, cutoff: f64, capacity: usize, method: Method) -> Result<Self> {
        periodic.check_cutoff(cutoff)?;
        // Room for the pairs at density ρ = N/L² (mean degree ρπr_c², half of it per
        // particle), plus 25 %.
        let density = capacity as f64 / (periodic.side() * periodic.side());
        let per_particle = 0.5 * density * std::f64::consts::PI * cutoff * cutoff;
        let pairs = (1.25 * per_particle * capacity as f64).min(1e9) as usize;
        Ok(Self {
            periodic,
            cutoff,
            requested: method,
            method,
            x: Vec::with_capacity(capacity),
            y: Vec::with_capacity(capacity),
            wrapped: 0,
            cells: CellList::new(periodic, cutoff, capacity),
            kd: None,
            pairs: PairList::with_capacity(pairs),
        })
    }

    /// The box.
    pub fn periodic(&self) -> Periodic {
        self.periodic
    }

    /// The cutoff r_c: pairs with r² < r_c² are neighbours.
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }

    /// The method asked for (possibly [`Method::Auto`]).
    pub fn requested_method(&self) -> Method {
        self.requested
    }

    /// The method the last rebuild used ([`Method::Auto`] resolved).
    pub fn method(&self) -> Method {
        self.method
    }

    /// Rebuilds for positions `xs`, `ys` (any real values: positions outside [0, L)
    /// are wrapped, and counted in [`NeighbourSearch::wrapped`]) and finds the pairs.
    ///
    /// Errors: slices of different lengths, a NaN or infinite coordinate, more than
    /// `u32::MAX` particles. On error the search holds no pairs.
    pub fn rebuild(&mut self, xs: &[f64], ys: &[f64]) -> Result<&PairList> {
        if xs.len() != ys.len() {
            self.fail();
            return Err(Error::LengthMismatch { x: xs.len(), y: ys.len() });
        }
        self.load(xs.len(), |i| [xs[i], ys[i]])?;
        self.search()
    }

    /// [`NeighbourSearch::rebuild`] from `[x, y]` points.
    pub fn rebuild_points(&mut self, points: &[[f64; 2]]) -> Result<&PairList> {
        self.load(points.len(), |i| points[i])?;
        self.search()
    }

    /// The pairs found by the last rebuild. Order: see [`Method`] in the crate docs
    /// (cell order for the cell list, (i, j) for the k-d tree and the brute force).
    pub fn pairs(&self) -> &PairList {
        &self.pairs
    }

    /// The wrapped positions of the last rebuild (x).
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The wrapped positions of the last rebuild (y).
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// How many coordinates of the last rebuild lay outside [0, L) and were wrapped.
    pub fn wrapped(&self) -> usize {
        self.wrapped
    }

    /// Bytes held by the search structure and the pair list (capacities).
    pub fn allocated_bytes(&self) -> usize {
        (self.x.capacity() + self.y.capacity()) * 8
            + self.cells.allocated_bytes()
            + self.kd.as_ref().map_or(0, KdSearch::allocated_bytes)
            + self.pairs.allocated_bytes()
    }

    /// The method [`Method::Auto`] picks for `count` particles: the cell list, which was
    /// faster than the k-d tree in every regime measured (N = 10³..10⁶ at mean degree 28,
    /// mean degree 0.5 to 200, and a clustered system; figures in docs/performance.md). The
    /// k-d tree stays available as an independent cross-check.
    pub fn auto_method(&self, count: usize) -> Method {
        let _ = count;
        Method::Cells
    }

    fn fail(&mut self) {
        self.x.clear();
        self.y.clear();
        self.pairs.reset(0);
    }

    fn load(&mut self, count: usize, point: impl Fn(usize) -> [f64; 2]) -> Result<()> {
        if count > u32::MAX as usize {
            self.fail();
            return Err(Error::TooManyParticles { count, limit: u32::MAX as usize });
        }
        self.x.clear();
        self.y.clear();
        self.wrapped = 0;
        for index in 0..count {
            let p = point(index);
            for (axis, v) in [('x', p[0]), ('y', p[1])] {
                if !v.is_finite() {
                    self.fail();
                    return Err(Error::NonFinitePosition { index, axis, value: v });
                }
            }
            let w = self.periodic.wrap(p);
            self.wrapped += (w[0] != p[0]) as usize + (w[1] != p[1]) as usize;
            self.x.push(w[0]);
            self.y.push(w[1]);
        }
        Ok(())
    }

    fn search(&mut self) -> Result<&PairList> {
        let count = self.x.len();
        let parallel = count >= PARALLEL_MIN_PARTICLES && rayon::current_num_threads() > 1;
        self.method = match self.requested {
            Method::Auto => self.auto_method(count),
            m => m,
        };
        match self.method {
            Method::Cells | Method::Auto => {
                self.cells.build(&self.x, &self.y);
                self.cells.collect(&mut self.pairs, parallel);
            }
            Method::Kdtree => {
                let kd = self.kd.get_or_insert_with(|| KdSearch::new(self.periodic, self.cutoff, count));
                if let Err(e) = kd.build(&self.x, &self.y, parallel) {
                    self.fail();
                    return Err(e);
                }
                kd.collect(&self.x, &self.y, &mut self.pairs, parallel);
            }
            Method::Brute => crate::brute::collect(&self.periodic, self.cutoff, &self.x, &self.y, &mut self.pairs),
        }
        Ok(&self.pairs)
    }
}
