//! Analytic surfaces with exact curvatures and mesh families for convergence tests.
