//! The `Flow` front: rescaling, option errors, rejected steps and adaptive halving.

use quadfit_flows::{FixBoundary, Flow, FlowError, FlowKind, FlowOptions, Preserve, Stepping};
use quadfit_mesh::shapes::{graph_grid, icosphere, GraphSurface};

#[test]
fn preserved_volume_and_area_stay_put() {
    let mesh = icosphere(3, 1.0);
    for (preserve, measure) in [
        (
            Preserve::Volume,
            (|m: &quadfit_mesh::TriMesh| m.signed_volume()) as fn(&_) -> f64,
        ),
        (Preserve::Area, |m: &quadfit_mesh::TriMesh| m.area()),
    ] {
        let mut options = FlowOptions::new(FlowKind::MeanCurvature, 1e-3);
        options.preserve = Some(preserve);
        let target = measure(&mesh);
        let mut flow = Flow::new(mesh.clone(), options).unwrap();
        for _ in 0..10 {
            flow.step().unwrap();
            assert!((measure(flow.mesh()) - target).abs() < 1e-12 * target);
        }
    }
}

#[test]
fn inconsistent_options_are_refused() {
    let open = graph_grid(8, &GraphSurface::default());
    let mut o = FlowOptions::new(FlowKind::MeanCurvature, 1e-3);
    o.preserve = Some(Preserve::Volume);
    assert!(matches!(
        Flow::new(open.clone(), o),
        Err(FlowError::Options(_))
    ));
    o.preserve = Some(Preserve::Area);
    o.fix_boundary = FixBoundary::C0;
    assert!(matches!(
        Flow::new(open.clone(), o),
        Err(FlowError::Options(_))
    ));
    // The semi-implicit mean curvature flow has no C1 boundary; the energy step has.
    let mut o = FlowOptions::new(FlowKind::MeanCurvature, 1e-3);
    o.fix_boundary = FixBoundary::C1;
    assert!(Flow::new(open.clone(), o).is_ok());
    o.stepping = Stepping::SemiImplicit;
    assert!(matches!(
        Flow::new(open.clone(), o),
        Err(FlowError::Options(_))
    ));
    // Helfrich and total curvature exist only as energy steps.
    let mut o = FlowOptions::new(FlowKind::TotalCurvature, 1e-3);
    o.stepping = Stepping::SemiImplicit;
    assert!(matches!(
        Flow::new(open.clone(), o),
        Err(FlowError::Options(_))
    ));
    let mut o = FlowOptions::new(FlowKind::Willmore, 1e-3);
    o.fix_boundary = FixBoundary::C1;
    assert!(Flow::new(open, o).is_ok());
}

/// A step whose energy does not fall far enough is rejected; the state stays the last good one;
/// with adaptive stepping τ is halved down to the minimum before giving up.
#[test]
fn rejected_steps_keep_the_last_good_state_and_adaptive_halves_tau() {
    let mesh = icosphere(2, 1.0);
    let mut o = FlowOptions::new(FlowKind::MeanCurvature, 1e-2);
    o.energy_tolerance = -0.5; // demand a 50% area decrease per step: never met
    let mut flow = Flow::new(mesh.clone(), o).unwrap();
    assert!(matches!(
        flow.step(),
        Err(FlowError::Rejected { step: 1, .. })
    ));
    assert_eq!(flow.mesh(), &mesh);
    assert_eq!(flow.time(), 0.0);
    o.adaptive = true;
    o.min_tau = 1e-2 / 8.0;
    let mut flow = Flow::new(mesh.clone(), o).unwrap();
    assert!(flow.step().is_err());
    assert_eq!(flow.halvings(), 3);
    assert_eq!(flow.tau(), 1e-2 / 8.0);
    assert_eq!(flow.mesh(), &mesh);
    // A normal tolerance accepts the step at once.
    let mut ok = Flow::new(
        mesh,
        FlowOptions {
            adaptive: true,
            ..FlowOptions::new(FlowKind::MeanCurvature, 1e-2)
        },
    )
    .unwrap();
    ok.step().unwrap();
    assert_eq!(ok.halvings(), 0);
    assert!(ok.observe().area < 4.0 * std::f64::consts::PI);
}

/// LU and BiCGStab give the same semi-implicit step to 1e-8 relative, for mean curvature flow
/// (three right-hand sides) and Willmore flow (the fourth-order system), on a regular icosphere.
#[test]
fn lu_and_bicgstab_steps_agree() {
    use quadfit_flows::SolverKind;
    let mesh = icosphere(4, 1.0);
    for (kind, tau) in [
        (FlowKind::MeanCurvature, 1e-3),
        (FlowKind::Willmore, 1e-4),
        (FlowKind::SurfaceDiffusion, 1e-4),
    ] {
        let mut meshes = Vec::new();
        for solver in [SolverKind::Lu, SolverKind::BiCgStab] {
            let mut bumpy = mesh.clone();
            bumpy
                .set_positions(
                    mesh.positions()
                        .iter()
                        .map(|p| p.map(|c| c * (1.0 + 0.1 * p[0] * p[1])))
                        .collect(),
                )
                .unwrap();
            let mut o = FlowOptions::new(kind, tau);
            o.solver = Some(solver);
            o.stepping = Stepping::SemiImplicit;
            let mut flow = Flow::new(bumpy, o).unwrap();
            for step in 0..3 {
                flow.step().unwrap();
                if step == 0 && solver == SolverKind::BiCgStab {
                    // The first step starts from the old positions: BiCGStab has to iterate
                    // (later MCF steps start from an extrapolated guess and may need one).
                    assert!(flow.observe().solver_iterations > 1);
                }
            }
            meshes.push(flow.mesh().clone());
        }
        let scale = meshes[0]
            .positions()
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for (p, q) in meshes[0].positions().iter().zip(meshes[1].positions()) {
            for k in 0..3 {
                assert!(
                    (p[k] - q[k]).abs() <= 1e-8 * scale,
                    "{kind:?}: {} vs {}",
                    p[k],
                    q[k]
                );
            }
        }
    }
}

/// A mesh without faces is refused by every flow and stepping with a typed error, instead of
/// steps that report empty sums (area and energy −0) as progress.
#[test]
fn a_mesh_without_faces_is_refused() {
    let points =
        quadfit_mesh::TriMesh::new(icosphere(1, 1.0).positions().to_vec(), vec![]).unwrap();
    for kind in [
        FlowKind::MeanCurvature,
        FlowKind::SurfaceDiffusion,
        FlowKind::Willmore,
    ] {
        for stepping in [Stepping::Energy, Stepping::SemiImplicit] {
            let mut options = FlowOptions::new(kind, 1e-3);
            options.stepping = stepping;
            let err = Flow::new(points.clone(), options).unwrap_err();
            assert_eq!(err, FlowError::NoFaces, "{kind:?}, {stepping:?}");
        }
    }
}

/// Zero-area input faces are refused up front (no step could pass the degeneracy check),
/// naming how many and the first.
#[test]
fn zero_area_input_faces_are_refused() {
    let mesh = icosphere(2, 1.0);
    let mut positions = mesh.positions().to_vec();
    let f = mesh.faces()[7];
    positions[f[2] as usize] = positions[f[1] as usize];
    let degenerate = quadfit_mesh::TriMesh::new(positions, mesh.faces().to_vec()).unwrap();
    let expected = (0..degenerate.face_count())
        .filter(|&g| degenerate.face_area_vector(g) == [0.0; 3])
        .collect::<Vec<_>>();
    assert!(expected.contains(&7));
    for kind in [FlowKind::MeanCurvature, FlowKind::Willmore] {
        let err = Flow::new(degenerate.clone(), FlowOptions::new(kind, 1e-3)).unwrap_err();
        assert_eq!(
            err,
            FlowError::DegenerateInput {
                count: expected.len(),
                first: expected[0]
            }
        );
    }
}

/// The cubic and corrected schemes drive every flow and stepping, the energy steps of the
/// curvature energies included (their curvature Jacobian is differentiated too). Only with
/// `cubic_refit`, whose frame is not differentiated, are those energy steps refused, with a
/// typed error rather than a silently different derivative.
#[test]
fn cubic_schemes_drive_every_flow_and_refits_are_refused_by_the_curvature_energy_steps() {
    use quadfit_stencil::FitOptions;
    let mesh = icosphere(2, 1.0);
    let curvature_kinds = [
        FlowKind::Willmore,
        FlowKind::TotalCurvature,
        FlowKind::Helfrich {
            spontaneous_curvature: -1.0,
        },
    ];
    for cubic in [FitOptions::cubic(), FitOptions::corrected()] {
        for (kind, stepping) in curvature_kinds
            .iter()
            .map(|&k| (k, Stepping::Energy))
            .chain([
                (FlowKind::MeanCurvature, Stepping::Energy),
                (FlowKind::SurfaceDiffusion, Stepping::Energy),
                (FlowKind::MeanCurvature, Stepping::SemiImplicit),
            ])
        {
            let mut o = FlowOptions::new(kind, 1e-4);
            o.fit = cubic;
            o.stepping = stepping;
            let mut flow = Flow::new(mesh.clone(), o).unwrap();
            flow.step()
                .unwrap_or_else(|e| panic!("{kind:?} {stepping:?} {:?}: {e}", cubic.scheme));
            assert!(flow
                .mesh()
                .positions()
                .iter()
                .flatten()
                .all(|x| x.is_finite()));
        }
        let refit = FitOptions {
            cubic_refit: true,
            ..cubic
        };
        for kind in curvature_kinds {
            let mut o = FlowOptions::new(kind, 1e-3);
            o.fit = refit;
            let Err(err) = Flow::new(mesh.clone(), o) else {
                panic!("{kind:?} with a refitted cubic scheme was accepted");
            };
            assert!(
                matches!(err, FlowError::UnsupportedScheme { scheme, .. } if scheme == cubic.scheme),
                "{err:?}"
            );
            assert!(err.to_string().contains("Jacobian"), "{err}");
        }
    }
}

/// `FlowOptions::new` fits the curvature energies with the cubic fit, its cull held, and adds
/// the roughness penalty; it observes the area flows with the adaptive scheme
/// (`docs/design.md` 4.1, *Which fit the energy sees*).
#[test]
fn default_fits_for_curvature_energies_and_area_flows() {
    use quadfit_flows::roughness_penalty::DEFAULT_ROUGHNESS_PENALTY;
    use quadfit_stencil::Scheme;
    let curvature = [
        FlowKind::Willmore,
        FlowKind::TotalCurvature,
        FlowKind::Helfrich {
            spontaneous_curvature: -1.0,
        },
    ];
    for kind in curvature {
        assert!(kind.is_curvature_energy(), "{kind:?}");
        let o = FlowOptions::new(kind, 1e-6);
        assert_eq!(o.fit.scheme, Scheme::Cubic, "{kind:?}");
        assert!(o.fit.hold_cull, "{kind:?}");
        assert_eq!(o.roughness_penalty, DEFAULT_ROUGHNESS_PENALTY, "{kind:?}");
        const { assert!(DEFAULT_ROUGHNESS_PENALTY > 0.0) };
    }
    for kind in [FlowKind::MeanCurvature, FlowKind::SurfaceDiffusion] {
        assert!(!kind.is_curvature_energy(), "{kind:?}");
        let o = FlowOptions::new(kind, 1e-6);
        assert_eq!(o.fit.scheme, Scheme::Adaptive, "{kind:?}");
        assert!(!o.fit.hold_cull, "{kind:?}");
        assert_eq!(o.roughness_penalty, 0.0, "{kind:?}");
    }
}
