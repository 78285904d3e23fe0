//! Classical baselines: cotangent Laplacian with mixed Voronoi areas, angle-deficit Gaussian curvature.
