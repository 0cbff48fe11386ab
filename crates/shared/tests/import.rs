//! Import of external trajectories into the `particles` table.

use shared::import::import_trajectory;

#[test]
fn csv_trajectory_is_imported_and_wrapped() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("traj.csv");
    std::fs::write(&path, "step,id,x,y,theta,extra\n0,0,1.0,2.0,0.5,9\n0,1,-0.5,10.5,1.0,9\n1,0,1.1,2.1,0.6,9\n")
        .unwrap();
    let (t, report) = import_trajectory(&path, 10.0).unwrap();
    assert_eq!((report.rows, report.steps, report.wrapped), (3, 2, 2));
    assert_eq!(t.x[1], 9.5);
    assert!((t.y[1] - 0.5).abs() < 1e-12);
    assert!(t.f_x[0].is_nan(), "labels unknown");
}

#[test]
fn duplicate_ids_missing_columns_and_nan_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("dup.csv");
    std::fs::write(&p, "step,id,x,y,theta\n0,3,1,1,0\n0,3,2,2,0\n").unwrap();
    let e = import_trajectory(&p, 10.0).unwrap_err().to_string();
    assert!(e.contains("dup.csv") && e.contains("`id`") && e.contains("twice"), "{e}");

    let p = dir.path().join("missing.csv");
    std::fs::write(&p, "step,id,x,y\n0,3,1,1\n").unwrap();
    let e = import_trajectory(&p, 10.0).unwrap_err().to_string();
    assert!(e.contains("missing.csv") && e.contains("theta"), "{e}");

    let p = dir.path().join("nan.csv");
    std::fs::write(&p, "step,id,x,y,theta\n0,3,NaN,1,0\n").unwrap();
    let e = import_trajectory(&p, 10.0).unwrap_err().to_string();
    assert!(e.contains("`x`") && e.contains("not finite"), "{e}");
}
