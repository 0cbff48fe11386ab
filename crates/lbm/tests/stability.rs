//! The stability sweep: the guard catches every blow-up (no non-finite state is kept),
//! grid-scale noise breaks BGK near τ = ½ while smooth and viscous runs survive, and the
//! table and chart are written.

use lbm::Operator;
use lbm::stability::{SweepConfig, SweepFlow, boundary, sweep, write};

#[test]
fn sweep_catches_blow_ups_and_writes_table_and_chart() {
    let cfg = SweepConfig {
        n: 16,
        steps: 300,
        taus: vec![0.50001, 0.8],
        machs: vec![0.3],
        operators: vec![Operator::Bgk, Operator::Trt { magic: 3.0 / 16.0 }, Operator::Mrt],
        flows: vec![SweepFlow::TaylorGreen, SweepFlow::Noise],
        ..SweepConfig::default()
    };
    let rows = sweep(&cfg).unwrap();
    assert_eq!(rows.len(), cfg.runs());
    assert!(
        rows.iter().all(|r| r.final_finite && r.final_mach.is_finite()),
        "the guard let a non-finite state through"
    );
    let find = |op: &str, flow: &str, tau: f64| {
        rows.iter().find(|r| r.operator == op && r.flow == flow && r.tau == tau).unwrap()
    };
    assert!(!find("bgk", "noise", 0.50001).stable(), "grid noise at tau - 1/2 = 1e-5 must blow up BGK");
    for op in ["bgk", "trt", "mrt"] {
        assert!(find(op, "noise", 0.8).stable() && find(op, "taylor_green", 0.8).stable(), "{op} at tau = 0.8");
    }
    assert_eq!(boundary(&rows, "bgk", "noise"), vec![(0.3, Some(0.8))]);
    let dir = tempfile::tempdir().unwrap();
    let files = write(&rows, dir.path()).unwrap();
    assert_eq!(files.len(), 3);
    let csv = std::fs::read_to_string(&files[0]).unwrap();
    assert_eq!(csv.lines().count(), rows.len() + 1);
    assert!(files.iter().all(|f| std::fs::metadata(f).unwrap().len() > 100));
}
