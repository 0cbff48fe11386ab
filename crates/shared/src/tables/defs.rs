//! The table definitions. Units are the scene's; angles in radians; forces are the force
//! *on* particle `i` (for pairs: on `j` it is the negative).

use super::table;

table! {
    /// `particles`: one row per particle per recorded step, with every force term
    /// written separately (the regression labels). Key: (step, id).
    ParticlesTable, "particles", PARTICLES_COLUMNS {
        /// Completed particle steps since the start.
        STEP step: u64,
        /// Particle index 0..N.
        ID id: u32,
        /// Position x in [0, L).
        X x: f64,
        /// Position y in [0, L).
        Y y: f64,
        /// Orientation angle θ (e = (cos θ, sin θ)).
        THETA theta: f64,
        /// Velocity x over the step (displacement / dt), noise included.
        VX vx: f64 | nullable,
        /// Velocity y.
        VY vy: f64 | nullable,
        /// Noise-free drift velocity F_i/γ_t + u(r_i), x (the deterministic part of the
        /// step's displacement / dt).
        DRIFT_X drift_x: f64 | nullable,
        /// Noise-free drift velocity, y.
        DRIFT_Y drift_y: f64 | nullable,
        /// Fluid velocity x at the particle's node.
        UX ux: f64 | nullable,
        /// Fluid velocity y.
        UY uy: f64 | nullable,
        /// Viscous stress σxx at the particle's node (σyy = −σxx).
        SXX sxx: f64 | nullable,
        /// Viscous stress σxy.
        SXY sxy: f64 | nullable,
        /// Σ_j f_ij, x.
        F_INT_X f_int_x: f64 | nullable,
        /// Σ_j f_ij, y.
        F_INT_Y f_int_y: f64 | nullable,
        /// Propulsion γ_t v0 e_i, x.
        F_PROP_X f_prop_x: f64 | nullable,
        /// Propulsion, y.
        F_PROP_Y f_prop_y: f64 | nullable,
        /// Hydrodynamic traction κ σ(r_i)·e_i, x.
        F_HYD_X f_hyd_x: f64 | nullable,
        /// Hydrodynamic traction, y.
        F_HYD_Y f_hyd_y: f64 | nullable,
        /// Total force F_i, x (the label; observation noise included if configured).
        F_X f_x: f64 | nullable,
        /// Total force F_i, y.
        F_Y f_y: f64 | nullable,
    }
}

table! {
    /// `pairs`: the exact pair force on `i` from `j` for every interacting pair i < j.
    PairsTable, "pairs", PAIRS_COLUMNS {
        /// Recorded step.
        STEP step: u64,
        /// Lower particle index.
        I i: u32,
        /// Higher particle index.
        J j: u32,
        /// f_ij, x (force on i; on j it is −f_ij).
        FX fx: f64,
        /// f_ij, y.
        FY fy: f64,
    }
}

table! {
    /// `fields`: the lattice at each recorded step. Key: (step, ix, iy).
    FieldsTable, "fields", FIELDS_COLUMNS {
        /// Recorded step.
        STEP step: u64,
        /// Node column index (x = (ix + ½)·dx is not implied: node ix sits at x = ix·dx).
        IX ix: u32,
        /// Node row index.
        IY iy: u32,
        /// Density ρ (mass / length²).
        RHO rho: f64,
        /// Velocity x (length / time).
        UX ux: f64,
        /// Velocity y.
        UY uy: f64,
        /// Viscous stress σxx.
        SXX sxx: f64,
        /// Viscous stress σxy.
        SXY sxy: f64,
        /// Viscous stress σyy.
        SYY syy: f64,
    }
}

table! {
    /// `edges`: the interaction graph, pairs i < j within the cutoff.
    EdgesTable, "edges", EDGES_COLUMNS {
        /// Step.
        STEP step: u64,
        /// Lower particle index.
        I i: u32,
        /// Higher particle index.
        J j: u32,
        /// Minimum-image r_i − r_j, x.
        DX dx: f64,
        /// Minimum-image r_i − r_j, y.
        DY dy: f64,
        /// |r_ij|².
        R2 r2: f64,
        /// θ_i − θ_j wrapped to (−π, π] (NaN/null without orientations).
        REL_ANGLE rel_angle: f64 | nullable,
    }
}

table! {
    /// `pair_predictions`: predicted pair forces of a model run.
    PairPredictionsTable, "pair_predictions", PAIR_PREDICTIONS_COLUMNS {
        /// Run label (model and condition).
        RUN run: String,
        /// Step.
        STEP step: u64,
        /// Lower index.
        I i: u32,
        /// Higher index.
        J j: u32,
        /// Predicted f̂_ij, x.
        FX fx: f64,
        /// Predicted f̂_ij, y.
        FY fy: f64,
    }
}

table! {
    /// `particle_predictions`: predicted per-particle forces of a model run.
    ParticlePredictionsTable, "particle_predictions", PARTICLE_PREDICTIONS_COLUMNS {
        /// Run label.
        RUN run: String,
        /// Step.
        STEP step: u64,
        /// Particle index.
        ID id: u32,
        /// Predicted F̃_i, x.
        FX fx: f64,
        /// Predicted F̃_i, y.
        FY fy: f64,
    }
}

table! {
    /// `persistence`: bars of the superlevel filtration (birth ≥ death), with the edges
    /// whose weights are the birth and death values (−1 where there is none: H0 bars are
    /// born with their vertex at p = 1, essential bars never die).
    PersistenceTable, "persistence", PERSISTENCE_COLUMNS {
        /// Run label.
        RUN run: String,
        /// Step.
        STEP step: u64,
        /// Homology dimension, 0 or 1.
        DIM dim: u32,
        /// Birth threshold p (the larger value).
        BIRTH birth: f64,
        /// Death threshold p (0 for essential bars).
        DEATH death: f64,
        /// True for bars that never die.
        ESSENTIAL essential: bool,
        /// Edge id (row in the step's edge list) whose weight is the birth; −1 if none.
        BIRTH_EDGE birth_edge: i64,
        /// Edge id whose weight is the death; −1 if none.
        DEATH_EDGE death_edge: i64,
    }
}

table! {
    /// `descriptors`: network descriptors per step (model.md §7). A null value is a
    /// descriptor that is undefined for that graph (the analysis crate documents when).
    DescriptorsTable, "descriptors", DESCRIPTORS_COLUMNS {
        /// Run label.
        RUN run: String,
        /// Step.
        STEP step: u64,
        /// Number of nodes.
        NODES nodes: u64,
        /// Number of undirected edges.
        EDGES edges: u64,
        /// 2E/N.
        MEAN_DEGREE mean_degree: f64 | nullable,
        /// Median degree.
        MEDIAN_DEGREE median_degree: f64 | nullable,
        /// Unweighted average clustering (zeros counted).
        AVG_CLUSTERING avg_clustering: f64 | nullable,
        /// Weighted (Onnela) average clustering.
        AVG_CLUSTERING_WEIGHTED avg_clustering_weighted: f64 | nullable,
        /// Degree assortativity.
        ASSORTATIVITY assortativity: f64 | nullable,
        /// Second-smallest eigenvalue of the normalised Laplacian.
        SPECTRAL_GAP spectral_gap: f64 | nullable,
        /// The same, weighted.
        SPECTRAL_GAP_WEIGHTED spectral_gap_weighted: f64 | nullable,
        /// Second-smallest eigenvalue of D − A.
        ALGEBRAIC_CONNECTIVITY algebraic_connectivity: f64 | nullable,
        /// Weighted Louvain modularity (mean over seeds).
        MODULARITY modularity: f64 | nullable,
        /// Standard deviation of the weighted modularity over seeds.
        MODULARITY_STD modularity_std: f64 | nullable,
        /// Unweighted Louvain modularity.
        MODULARITY_UNWEIGHTED modularity_unweighted: f64 | nullable,
        /// Standard deviation of the unweighted modularity over seeds.
        MODULARITY_UNWEIGHTED_STD modularity_unweighted_std: f64 | nullable,
        /// Variance of cos(θ_i − angle of Σ_j f_ij).
        FORCE_ALIGNMENT_VARIANCE force_alignment_variance: f64 | nullable,
        /// Σ over edges of ‖f_ij‖.
        INTERACTION_STRENGTH interaction_strength: f64 | nullable,
        /// Mean edge length.
        AVG_EDGE_DISTANCE avg_edge_distance: f64 | nullable,
        /// Population variance of edge length.
        DISTANCE_VARIANCE distance_variance: f64 | nullable,
        /// Distinct triangles.
        TRIANGLES triangles: f64 | nullable,
        /// Mean shortest-path length in hops over the largest component.
        AVG_SHORTEST_PATH avg_shortest_path: f64 | nullable,
        /// Whether the graph is connected.
        CONNECTED connected: bool,
        /// Number of connected components.
        COMPONENTS components: u64,
        /// Size of the largest component.
        LARGEST_COMPONENT largest_component: u64,
        /// Unnormalised rich-club coefficient at k = round(mean degree).
        RICH_CLUB rich_club: f64 | nullable,
    }
}

table! {
    /// `node_metrics`: per-node centralities.
    NodeMetricsTable, "node_metrics", NODE_METRICS_COLUMNS {
        /// Run label.
        RUN run: String,
        /// Step.
        STEP step: u64,
        /// Node id.
        ID id: u32,
        /// Degree.
        DEGREE degree: u64,
        /// Local clustering.
        CLUSTERING clustering: f64 | nullable,
        /// Closeness (wf_improved).
        CLOSENESS closeness: f64 | nullable,
        /// Betweenness (normalised, no endpoints).
        BETWEENNESS betweenness: f64 | nullable,
        /// Eigenvector centrality (L2-normalised).
        EIGENVECTOR eigenvector: f64 | nullable,
        /// Katz centrality (α = 0.9/λ_max, β = 1, L2-normalised).
        KATZ katz: f64 | nullable,
    }
}

table! {
    /// `edge_metrics`: per-edge Ollivier–Ricci curvature.
    EdgeMetricsTable, "edge_metrics", EDGE_METRICS_COLUMNS {
        /// Run label.
        RUN run: String,
        /// Step.
        STEP step: u64,
        /// Lower index.
        I i: u32,
        /// Higher index.
        J j: u32,
        /// Ollivier–Ricci curvature κ(i, j).
        RICCI ricci: f64 | nullable,
    }
}

table! {
    /// `metrics`: regression and topology metrics of one trained run (model.md §8).
    MetricsTable, "metrics", METRICS_COLUMNS {
        /// Run label.
        RUN run: String,
        /// Ablation condition.
        CONDITION condition: String,
        /// Training seed.
        SEED seed: u64,
        /// Strength of the structural term (λ_topo for the full model).
        LAMBDA lambda: f64,
        /// Which data split the metrics are on (`test`, `validation`).
        SPLIT split: String,
        /// Mean squared error of per-particle force components.
        MSE mse: f64 | nullable,
        /// √MSE.
        RMSE rmse: f64 | nullable,
        /// Mean absolute error.
        MAE mae: f64 | nullable,
        /// Median absolute error.
        MEDIAN_AE median_ae: f64 | nullable,
        /// Mean absolute percentage error (near-zero rule in the learning crates).
        MAPE mape: f64 | nullable,
        /// Largest error norm ‖F̂ − F‖ over particles.
        MAX_ERROR max_error: f64 | nullable,
        /// Largest |error| in x.
        MAX_ERROR_X max_error_x: f64 | nullable,
        /// Largest |error| in y.
        MAX_ERROR_Y max_error_y: f64 | nullable,
        /// Coefficient of determination over both components.
        R2 r2: f64 | nullable,
        /// R² of the pair forces.
        PAIR_R2 pair_r2: f64 | nullable,
        /// Mean dominant (longest finite) H0 lifetime.
        H0_DOMINANT_LIFETIME h0_dominant_lifetime: f64 | nullable,
        /// Mean H1 lifetime.
        H1_MEAN_LIFETIME h1_mean_lifetime: f64 | nullable,
        /// Median H1 lifetime.
        H1_MEDIAN_LIFETIME h1_median_lifetime: f64 | nullable,
        /// Mean number of H1 bars longer than ε per snapshot.
        H1_BARS_ABOVE_EPS h1_bars_above_eps: f64 | nullable,
        /// Mean spectral gap of the predicted networks.
        SPECTRAL_GAP spectral_gap: f64 | nullable,
        /// Mean triangle count of the predicted networks.
        TRIANGLES triangles: f64 | nullable,
        /// Mean bottleneck distance (L∞ ground metric) between the predicted and the true
        /// network's H0 diagram (both min-max normalised, as in the persistence table).
        BOTTLENECK_H0 bottleneck_h0: f64 | nullable,
        /// The same for H1.
        BOTTLENECK_H1 bottleneck_h1: f64 | nullable,
        /// Mean 1-Wasserstein distance (L∞ ground metric) between the predicted and the
        /// true H0 diagram.
        WASSERSTEIN_H0 wasserstein_h0: f64 | nullable,
        /// The same for H1.
        WASSERSTEIN_H1 wasserstein_h1: f64 | nullable,
        /// The run's model-selection loss: its best validation data loss (MSE form).
        VALIDATION_LOSS validation_loss: f64 | nullable,
    }
}

/// The Arrow schema of the table called `name` (as in [`TABLE_NAMES`]).
pub fn schema_of(name: &str) -> Option<arrow::datatypes::SchemaRef> {
    use super::Table;
    Some(match name {
        "particles" => ParticlesTable::schema(),
        "pairs" => PairsTable::schema(),
        "fields" => FieldsTable::schema(),
        "edges" => EdgesTable::schema(),
        "pair_predictions" => PairPredictionsTable::schema(),
        "particle_predictions" => ParticlePredictionsTable::schema(),
        "persistence" => PersistenceTable::schema(),
        "descriptors" => DescriptorsTable::schema(),
        "node_metrics" => NodeMetricsTable::schema(),
        "edge_metrics" => EdgeMetricsTable::schema(),
        "metrics" => MetricsTable::schema(),
        _ => return None,
    })
}

/// All table names, in model.md §4 order.
pub const TABLE_NAMES: &[&str] = &[
    "particles",
    "pairs",
    "fields",
    "edges",
    "pair_predictions",
    "particle_predictions",
    "persistence",
    "descriptors",
    "node_metrics",
    "edge_metrics",
    "metrics",
];
