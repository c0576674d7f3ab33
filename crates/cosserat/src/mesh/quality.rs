//! Mesh quality measures: triangle areas, angles, the worst triangle, valence histograms.
