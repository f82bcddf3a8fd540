//! P-families of admissible trajectories: exact boundary conditions for every `p`.

use pendulab_core::family::{self, HermiteBump, RefPoint, TrajectoryFamily};
use pendulab_core::model::Vec2;
use proptest::prelude::*;

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + scale)
}

proptest! {
    #[test]
    fn hermite_bump_meets_both_ends_for_every_p(
        np in 1usize..=4,
        p in prop::array::uniform4(-1.0..1.0f64),
        s0 in -0.2..0.2f64, sd0 in -2.0..2.0f64,
        sf in -0.2..0.2f64, sdf in -2.0..2.0f64,
        tau_c in 0.01..5.0f64,
    ) {
        let fam = HermiteBump::new(np).unwrap();
        let (xi0, xi_f) = (Vec2::new(s0, sd0), Vec2::new(sf, sdf));
        let a = fam.eval(&xi0, &xi_f, &p[..np], tau_c, 0.0);
        let b = fam.eval(&xi0, &xi_f, &p[..np], tau_c, tau_c);
        let scale = 1.0 + sd0.abs() + sdf.abs() + p.iter().map(|v| v.abs()).sum::<f64>() / tau_c;
        prop_assert!(close(a.pos, s0, scale), "s(0) = {} vs {}", a.pos, s0);
        prop_assert!(close(a.vel, sd0, scale), "s'(0) = {} vs {}", a.vel, sd0);
        prop_assert!(close(b.pos, sf, scale), "s(tau_c) = {} vs {}", b.pos, sf);
        prop_assert!(close(b.vel, sdf, scale), "s'(tau_c) = {} vs {}", b.vel, sdf);
    }

    #[test]
    fn derivatives_and_sensitivities_are_consistent(
        np in 1usize..=4,
        p in prop::array::uniform4(-1.0..1.0f64),
        s0 in -0.2..0.2f64, sd0 in -2.0..2.0f64,
        tau_c in 0.1..2.0f64, o in 0.05..0.95f64,
    ) {
        let fam = HermiteBump::new(np).unwrap();
        let (xi0, xi_f) = (Vec2::new(s0, sd0), Vec2::new(0.01, 0.0));
        let tau = o * tau_c;
        let mut dp = [RefPoint::default(); 4];
        let r = fam.eval_with_sensitivity(&xi0, &xi_f, &p[..np], tau_c, tau, &mut dp);
        // The reference alone (the tracking law's per-step call) is the same reference.
        prop_assert_eq!(fam.eval(&xi0, &xi_f, &p[..np], tau_c, tau), r);
        let h = 1e-6 * tau_c;
        let rp = fam.eval(&xi0, &xi_f, &p[..np], tau_c, tau + h);
        let rm = fam.eval(&xi0, &xi_f, &p[..np], tau_c, tau - h);
        // s_ref' and s_ref'' are the time derivatives of s_ref and s_ref'.
        prop_assert!((r.vel - (rp.pos - rm.pos) / (2.0 * h)).abs() < 1e-5 * (1.0 + r.vel.abs()));
        prop_assert!((r.acc - (rp.vel - rm.vel) / (2.0 * h)).abs() < 1e-4 * (1.0 + r.acc.abs()));
        // The closed-form sensitivities agree with the trait's finite differences.
        struct Fd(HermiteBump);
        impl TrajectoryFamily for Fd {
            fn name(&self) -> &'static str { "fd" }
            fn n_params(&self) -> usize { self.0.n_params() }
            fn eval(&self, a: &Vec2, b: &Vec2, p: &[f64], t: f64, tau: f64) -> RefPoint { self.0.eval(a, b, p, t, tau) }
        }
        let mut fd = [RefPoint::default(); 4];
        Fd(fam).eval_with_sensitivity(&xi0, &xi_f, &p[..np], tau_c, tau, &mut fd);
        for i in 0..np {
            prop_assert!((dp[i].pos - fd[i].pos).abs() < 1e-6);
            prop_assert!((dp[i].vel - fd[i].vel).abs() < 1e-5 * (1.0 + dp[i].vel.abs()));
            prop_assert!((dp[i].acc - fd[i].acc).abs() < 1e-4 * (1.0 + dp[i].acc.abs()));
        }
    }
}

proptest! {
    #[test]
    fn the_tabulated_basis_and_the_intervals_polynomial_give_the_family_itself(
        np in 1usize..=4,
        p in prop::array::uniform4(-1.0..1.0f64),
        s0 in -0.2..0.2f64, sd0 in -2.0..2.0f64,
        sf in -0.2..0.2f64, sdf in -2.0..2.0f64,
        tau_c in 0.05..3.0f64, o in 0.0..=1.0f64,
    ) {
        let fam = HermiteBump::new(np).unwrap();
        let (xi0, xi_f) = (Vec2::new(s0, sd0), Vec2::new(sf, sdf));
        let tau = o * tau_c;
        let mut d1 = [RefPoint::default(); 4];
        let r1 = fam.eval_with_sensitivity(&xi0, &xi_f, &p[..np], tau_c, tau, &mut d1);
        let basis = fam.basis(tau_c, tau).expect("hermite-bump is linear");
        let mut d2 = [RefPoint::default(); 4];
        let r2 = basis.eval(&xi0, &xi_f, &p[..np], &mut d2);
        let scale = (1.0 + sd0.abs() + sdf.abs() + 4.0 / tau_c) / (tau_c * tau_c);
        for (a, b) in [(r1.pos, r2.pos), (r1.vel, r2.vel), (r1.acc, r2.acc)] {
            prop_assert!(close(a, b, 10.0 * scale), "{a} vs {b}");
        }
        for k in 0..np {
            prop_assert!(close(d1[k].pos, d2[k].pos, scale));
            prop_assert!(close(d1[k].vel, d2[k].vel, scale));
            prop_assert!(close(d1[k].acc, d2[k].acc, scale));
        }
        // The tracking law's per-step polynomial in x = 2 o - 1 against the family's
        // own evaluation in o: coefficients derived by hand, checked here everywhere.
        let poly = fam.polynomial(&xi0, &xi_f, &p[..np], tau_c).expect("hermite-bump is one");
        let r3 = poly.at(tau);
        for (a, b) in [(r1.pos, r3.pos), (r1.vel, r3.vel), (r1.acc, r3.acc)] {
            prop_assert!(close(a, b, 10.0 * scale), "{a} vs {b}");
        }
        // Past np the bumps' coefficients are not read: a longer p changes nothing.
        let all = fam.polynomial(&xi0, &xi_f, &p, tau_c).unwrap();
        prop_assert_eq!(all, poly);
    }
}

#[test]
fn a_polynomial_that_is_one_everywhere_has_no_rate() {
    // The Hermite join from (1, 0) to (1, 0) with p = 0 is the constant 1: its
    // coefficients (1/2 + 1/2 at x^0, -3/4 + 3/4 at x^1, ...) cancel exactly.
    let fam = HermiteBump::new(4).unwrap();
    let one = Vec2::new(1.0, 0.0);
    let poly = fam.polynomial(&one, &one, &[0.0; 4], 0.7).unwrap();
    for tau in [0.0, 0.1, 0.35, 0.7] {
        let r = poly.at(tau);
        assert_eq!((r.pos, r.vel, r.acc), (1.0, 0.0, 0.0), "tau = {tau}");
    }
}

#[test]
fn bumps_are_independent_shapes_of_unit_size() {
    // Each bump alone: the first three have peak magnitude near 1, the fourth (b P3 as
    // in the machine notes) about 0.32, and each is a distinct shape (even / odd / even
    // with two sign changes / odd with three), so np parameters span np dimensions.
    let zero = Vec2::zeros();
    let mut peaks = [0.0f64; 4];
    let n = 1001;
    let mut samples = vec![[0.0; 4]; n];
    for k in 0..4 {
        let fam = HermiteBump::new(k + 1).unwrap();
        let mut p = [0.0; 4];
        p[k] = 1.0;
        for (i, row) in samples.iter_mut().enumerate() {
            let o = i as f64 / (n - 1) as f64;
            let v = fam.eval(&zero, &zero, &p[..=k], 1.0, o).pos;
            row[k] = v;
            peaks[k] = peaks[k].max(v.abs());
        }
    }
    assert!((peaks[0] - 1.0).abs() < 1e-12);
    assert!((0.8..=1.0).contains(&peaks[1]), "{peaks:?}");
    assert!((0.9..=1.0 + 1e-12).contains(&peaks[2]), "{peaks:?}");
    assert!((0.3..=0.35).contains(&peaks[3]), "{peaks:?}");
    // Gram matrix of the sampled shapes is well conditioned.
    let gram = nalgebra::Matrix4::from_fn(|a, b| samples.iter().map(|r| r[a] * r[b]).sum::<f64>());
    let eig = gram.symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    assert!(lo > 1e-3 * hi, "bumps nearly dependent: {eig:?}");
}

#[test]
fn families_by_name() {
    assert!(family::by_name("hermite-bump", 2).is_some());
    assert!(family::by_name("hermite-bump", 0).is_none());
    assert!(family::by_name("hermite-bump", 4).is_some());
    assert!(family::by_name("hermite-bump", 5).is_none());
    assert!(family::by_name("spline", 1).is_none());
}
