//! Diagram distances against GUDHI (the fixture of `tests/reference/distances.py`), against
//! brute force on tiny diagrams, and their metric and stability properties.

mod common;

use common::random_graph;
use shared::rng::SplitMix64;
use topology::{GraphRef, Ground, PersistenceOptions, bottleneck, optimal_matching, persistence, wasserstein};

type Points = Vec<(f64, f64)>;
type Dist = Box<dyn Fn(&[(f64, f64)], &[(f64, f64)]) -> f64>;

fn parse_points(v: &serde_json::Value) -> Points {
    v.as_array().unwrap().iter().map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap())).collect()
}

fn swapped(p: &[(f64, f64)]) -> Points {
    p.iter().map(|&(b, d)| (d, b)).collect()
}

fn close(x: f64, reference: f64) -> bool {
    (x - reference).abs() <= 1e-9 * reference.abs() + 1e-15
}

/// Checks that `pairs` lists every point of a and of b once and that `cost` is their sum.
fn check_matching(a: &[(f64, f64)], b: &[(f64, f64)], order: f64, ground: Ground) -> f64 {
    let m = optimal_matching(a, b, order, ground);
    let (mut seen_a, mut seen_b) = (vec![0; a.len()], vec![0; b.len()]);
    let mut cost = 0.0;
    for &pair in &m.pairs {
        match pair {
            (Some(i), Some(j)) => {
                seen_a[i] += 1;
                seen_b[j] += 1;
                cost += ground.dist(a[i], b[j]).powf(order);
            }
            (Some(i), None) => {
                seen_a[i] += 1;
                cost += ground.to_diagonal(a[i]).powf(order);
            }
            (None, Some(j)) => {
                seen_b[j] += 1;
                cost += ground.to_diagonal(b[j]).powf(order);
            }
            (None, None) => panic!("diagonal-to-diagonal pair listed"),
        }
    }
    assert!(seen_a.iter().chain(&seen_b).all(|&c| c == 1), "{:?}", m.pairs);
    assert!((cost - m.cost).abs() <= 1e-12 * (1.0 + cost), "{cost} vs {}", m.cost);
    m.cost
}

#[test]
fn agrees_with_gudhi_on_the_fixture() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference/distances.json");
    let fixture: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let cases = fixture["cases"].as_array().unwrap();
    assert!(cases.len() >= 100);
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for (k, case) in cases.iter().enumerate() {
        let (a, b) = (parse_points(&case["a"]), parse_points(&case["b"]));
        let values: [(&str, Dist); 5] = [
            ("bottleneck", Box::new(bottleneck)),
            ("w1_inf", Box::new(|a, b| wasserstein(a, b, 1.0, Ground::LInf))),
            ("w2_l2", Box::new(|a, b| wasserstein(a, b, 2.0, Ground::L2))),
            ("w2_inf", Box::new(|a, b| wasserstein(a, b, 2.0, Ground::LInf))),
            ("w1_l2", Box::new(|a, b| wasserstein(a, b, 1.0, Ground::L2))),
        ];
        for (name, f) in &values {
            let reference = case[*name].as_f64().unwrap();
            // Both orientations of the points, and both argument orders.
            for got in [f(&a, &b), f(&swapped(&a), &swapped(&b)), f(&b, &a)] {
                assert!(close(got, reference), "case {k} ({}) {name}: {got} vs GUDHI {reference}", case["kind"]);
                if reference > 0.0 {
                    worst = worst.max((got - reference).abs() / reference);
                }
                checked += 1;
            }
        }
        for (order, ground) in [(1.0, Ground::LInf), (2.0, Ground::L2)] {
            check_matching(&a, &b, order, ground);
        }
    }
    println!("{} cases, {checked} values, largest relative difference to GUDHI {worst:.3e}", cases.len());
}

/// All matchings of a tiny pair of diagrams: (W_p^p, bottleneck).
fn brute_force(a: &[(f64, f64)], b: &[(f64, f64)], order: f64, ground: Ground) -> (f64, f64) {
    fn rec(
        i: usize,
        a: &[(f64, f64)],
        b: &[(f64, f64)],
        used: &mut Vec<bool>,
        acc: (f64, f64),
        order: f64,
        g: Ground,
        best: &mut (f64, f64),
    ) {
        if i == a.len() {
            let mut acc = acc;
            for (j, &q) in b.iter().enumerate() {
                if !used[j] {
                    acc.0 += g.to_diagonal(q).powf(order);
                    acc.1 = acc.1.max(Ground::LInf.to_diagonal(q));
                }
            }
            best.0 = best.0.min(acc.0);
            best.1 = best.1.min(acc.1);
            return;
        }
        let p = a[i];
        let diag = (acc.0 + g.to_diagonal(p).powf(order), acc.1.max(Ground::LInf.to_diagonal(p)));
        rec(i + 1, a, b, used, diag, order, g, best);
        for j in 0..b.len() {
            if !used[j] {
                used[j] = true;
                let m = (acc.0 + g.dist(p, b[j]).powf(order), acc.1.max(Ground::LInf.dist(p, b[j])));
                rec(i + 1, a, b, used, m, order, g, best);
                used[j] = false;
            }
        }
    }
    let mut best = (f64::INFINITY, f64::INFINITY);
    rec(0, a, b, &mut vec![false; b.len()], (0.0, 0.0), order, ground, &mut best);
    best
}

fn random_diagram(rng: &mut SplitMix64, max_len: u64, grid: bool) -> Points {
    let n = rng.below(max_len + 1) as usize;
    (0..n)
        .map(|_| {
            let (x, y) = if grid {
                (rng.below(5) as f64 / 4.0, rng.below(5) as f64 / 4.0)
            } else {
                (rng.uniform(), rng.uniform())
            };
            (x.max(y), x.min(y))
        })
        .collect()
}

#[test]
fn matches_brute_force_on_tiny_diagrams() {
    let mut rng = SplitMix64::new(7);
    for case in 0..400 {
        let grid = case % 2 == 0;
        let (a, b) = (random_diagram(&mut rng, 5, grid), random_diagram(&mut rng, 4, grid));
        for (order, ground) in [(1.0, Ground::LInf), (2.0, Ground::L2), (1.5, Ground::L2), (3.0, Ground::LInf)] {
            let (cost, bn) = brute_force(&a, &b, order, ground);
            let got = check_matching(&a, &b, order, ground);
            assert!((got - cost).abs() <= 1e-12 * (1.0 + cost), "case {case}: {got} vs brute force {cost}");
            assert_eq!(bottleneck(&a, &b), bn, "case {case}");
        }
    }
}

#[test]
fn metric_properties() {
    let mut rng = SplitMix64::new(11);
    let dists: [(&str, Dist); 4] = [
        ("bottleneck", Box::new(bottleneck)),
        ("w1_inf", Box::new(|a, b| wasserstein(a, b, 1.0, Ground::LInf))),
        ("w2_inf", Box::new(|a, b| wasserstein(a, b, 2.0, Ground::LInf))),
        ("w2_l2", Box::new(|a, b| wasserstein(a, b, 2.0, Ground::L2))),
    ];
    for case in 0..120 {
        let grid = case % 3 == 0;
        let x = random_diagram(&mut rng, 25, grid);
        let y = random_diagram(&mut rng, 25, grid);
        let z = random_diagram(&mut rng, 25, grid);
        for (name, d) in &dists {
            assert_eq!(d(&x, &x), 0.0, "case {case} {name}: d(x, x)");
            let (xy, yx) = (d(&x, &y), d(&y, &x));
            assert!((xy - yx).abs() <= 1e-12 * (1.0 + xy), "case {case} {name}: {xy} vs {yx}");
            let (yz, xz) = (d(&y, &z), d(&x, &z));
            assert!(xz <= xy + yz + 1e-12, "case {case} {name}: triangle {xz} > {xy} + {yz}");
        }
        let bn = bottleneck(&x, &y);
        for order in [1.0, 2.0, 3.5] {
            let w = wasserstein(&x, &y, order, Ground::LInf);
            assert!(bn <= w + 1e-12, "case {case}: bottleneck {bn} > W{order} {w}");
        }
    }
}

#[test]
fn bottleneck_of_two_weightings_is_at_most_the_largest_weight_change() {
    let mut rng = SplitMix64::new(5);
    let mut largest_ratio: f64 = 0.0;
    let opts = PersistenceOptions::default();
    for case in 0..120 {
        let nodes = 4 + rng.below(10) as usize;
        let (i, j, w) = if case % 3 == 0 {
            random_graph(&mut rng, nodes, 0.6, common::tied)
        } else {
            random_graph(&mut rng, nodes, 0.6, |r| r.uniform())
        };
        let h = [1e-3, 0.05, 0.3][case % 3];
        let w2: Vec<f64> = w.iter().map(|&x| (x + h * (2.0 * rng.uniform() - 1.0)).clamp(0.0, 1.0)).collect();
        let dw = w.iter().zip(&w2).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let da = persistence(GraphRef::new(nodes, &i, &j, &w), &opts).unwrap();
        let db = persistence(GraphRef::new(nodes, &i, &j, &w2), &opts).unwrap();
        for dim in [0, 1] {
            // Every bar, the essential ones with death 0.
            let pa: Points = da.dim(dim).map(|b| (b.birth, b.death)).collect();
            let pb: Points = db.dim(dim).map(|b| (b.birth, b.death)).collect();
            let d = bottleneck(&pa, &pb);
            assert!(d <= dw + 1e-12, "case {case} dim {dim}: bottleneck {d} > {dw}");
            if dw > 0.0 {
                largest_ratio = largest_ratio.max(d / dw);
            }
        }
    }
    assert!(largest_ratio > 0.5, "largest ratio {largest_ratio}");
}

#[test]
fn a_few_hundred_points() {
    let mut rng = SplitMix64::new(3);
    let a: Points = (0..300).map(|_| (rng.uniform(), rng.uniform())).map(|(x, y)| (x.max(y), x.min(y))).collect();
    let b: Points = a.iter().map(|&(x, y)| (x + 0.01 * rng.uniform(), y)).collect();
    let bn = bottleneck(&a, &b);
    assert!(bn <= 0.01, "{bn}");
    let w = check_matching(&a, &b, 2.0, Ground::L2);
    assert!(w <= 300.0 * 1e-4, "{w}");
}
