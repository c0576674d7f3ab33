//! Per-vertex discrete geometry (paper §5.1–5.2): convected basis, normal, metric, Christoffel
//! symbols and curvature tensor.
