//! The edge-list reader followed by persistence and the topological loss. The first
//! byte picks the format (CSV or Parquet) and the options; the rest is the file.
//! Bars lie in [0, 1] with birth ≥ death (the filtration runs from weight 1 down), H0
//! bars are born at 1, there is one essential H0 bar per connected component and, with
//! zero-length bars kept, one H0 bar per node.
#![no_main]

use activeforce_fuzz::{init, one_line, scratch};
use libfuzzer_sys::fuzz_target;
use topology::{LossConfig, LossWorkspace, PersistenceOptions, Workspace};

fn components(nodes: usize, i: &[u32], j: &[u32]) -> usize {
    let mut parent: Vec<usize> = (0..nodes).collect();
    fn root(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let mut count = nodes;
    for (&a, &b) in i.iter().zip(j) {
        let (ra, rb) = (root(&mut parent, a as usize), root(&mut parent, b as usize));
        if ra != rb {
            parent[ra] = rb;
            count -= 1;
        }
    }
    count
}

fuzz_target!(|data: &[u8]| {
    init();
    let Some((&select, file)) = data.split_first() else { return };
    let path = scratch(if select & 1 == 0 { "edges.csv" } else { "edges.parquet" }, file);
    let graphs = match topology::io::read_edge_list(&path, None) {
        Ok(g) => g,
        Err(e) => return one_line(&e),
    };
    let keep = select & 2 != 0;
    let options = PersistenceOptions { keep_zero_length: keep };
    let (mut ws, mut lws) = (Workspace::new(), LossWorkspace::default());
    for mut g in graphs {
        if select & 4 != 0 {
            let raw = std::mem::take(&mut g.w);
            if let Err(e) = topology::normalise(&raw, &mut g.w) {
                one_line(&e);
                continue;
            }
        }
        match ws.compute(g.as_ref(), &options) {
            Err(e) => one_line(&e),
            Ok(d) => {
                let h0: Vec<_> = d.bars.iter().filter(|b| b.dim == 0).collect();
                let essential = h0.iter().filter(|b| b.essential).count();
                assert_eq!(essential, components(g.nodes, &g.i, &g.j), "essential H0 bars ≠ components");
                if keep {
                    assert_eq!(h0.len(), g.nodes, "H0 bars ≠ nodes with zero-length bars kept");
                }
                // The filtration runs from weight 1 down to 0: births ≥ deaths.
                for b in &d.bars {
                    assert!((0.0..=1.0).contains(&b.death) && b.death <= b.birth && b.birth <= 1.0, "{b:?}");
                    assert!(b.dim > 0 || b.birth == 1.0, "an H0 bar not born at 1: {b:?}");
                }
            }
        }
        if let Err(e) = lws.loss(g.as_ref(), &LossConfig::default()) {
            one_line(&e);
        }
    }
});
