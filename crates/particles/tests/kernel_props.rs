//! Property tests of the pair kernel: exact antisymmetry (Newton's third law) and
//! E(2) equivariance under random rotations and reflections.

use particles::kernel::{PairParams, pair_force};
use proptest::prelude::*;
use shared::scene::ForceConfig;

fn params(beta: f64, chi: f64, amplitude: f64) -> PairParams {
    PairParams::new(&ForceConfig { beta, chi, amplitude, ..ForceConfig::default() })
}

fn unit(a: f64) -> [f64; 2] {
    [a.cos(), a.sin()]
}

fn rot(m: [[f64; 2]; 2], v: [f64; 2]) -> [f64; 2] {
    [m[0][0] * v[0] + m[0][1] * v[1], m[1][0] * v[0] + m[1][1] * v[1]]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn antisymmetric_to_the_last_bit(
        r in 0.3f64..3.2, phi in 0.0f64..6.3, ai in 0.0f64..6.3, aj in 0.0f64..6.3,
        beta in -1.0f64..1.0, chi in -1.0f64..1.0, amp in -2.0f64..2.0,
    ) {
        let p = params(beta, chi, amp);
        let r_ij = [r * phi.cos(), r * phi.sin()];
        let (ei, ej) = (unit(ai), unit(aj));
        let f_ij = pair_force(r_ij, ei, ej, &p);
        let f_ji = pair_force([-r_ij[0], -r_ij[1]], ej, ei, &p);
        prop_assert_eq!(f_ji, [-f_ij[0], -f_ij[1]]);
        // Central: along r_ij.
        let cross = f_ij[0] * r_ij[1] - f_ij[1] * r_ij[0];
        prop_assert!(cross.abs() <= 1e-12 * (f_ij[0].hypot(f_ij[1]) * r + 1.0));
    }

    #[test]
    fn equivariant_under_rotations_and_reflections(
        r in 0.4f64..3.2, phi in 0.0f64..6.3, ai in 0.0f64..6.3, aj in 0.0f64..6.3,
        g in 0.0f64..6.3, reflect in any::<bool>(),
    ) {
        let p = params(0.5, 0.3, 1.0);
        let (c, s) = (g.cos(), g.sin());
        // A rotation, or a rotation composed with the reflection y → −y.
        let m = if reflect { [[c, s], [s, -c]] } else { [[c, -s], [s, c]] };
        let r_ij = [r * phi.cos(), r * phi.sin()];
        let (ei, ej) = (unit(ai), unit(aj));
        let f = pair_force(r_ij, ei, ej, &p);
        let fr = pair_force(rot(m, r_ij), rot(m, ei), rot(m, ej), &p);
        let want = rot(m, f);
        let scale = f[0].hypot(f[1]) + 1.0;
        prop_assert!((fr[0] - want[0]).abs() <= 1e-12 * scale && (fr[1] - want[1]).abs() <= 1e-12 * scale,
            "{:?} vs {:?}", fr, want);
    }
}

#[test]
fn zero_beyond_the_cutoff_and_nonzero_inside_when_a_is_nonzero() {
    let p = params(0.5, 0.3, 1.0);
    assert_eq!(pair_force([3.0, 0.0], unit(0.1), unit(0.2), &p), [0.0, 0.0]);
    assert_eq!(pair_force([2.5, 2.5], unit(0.1), unit(0.2), &p), [0.0, 0.0]);
    // Inside the cutoff the angular factor 1 + β(c_i² + c_j² − 1) + χ e_i·e_j ≥ 1 − β − χ > 0.
    let f = pair_force([2.9, 0.0], unit(1.0), unit(2.0), &p);
    assert!(f[0] != 0.0);
}
