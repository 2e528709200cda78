//! # tetmesh — multi-material tetrahedral meshes of labelled volumes
//!
//! Will hold dual contouring of labelled voxel grids into conforming multi-material tet meshes
//! (thesis ch. 7.2), adaptive interiors, and quality improvement: interface smoothing,
//! optimisation on the Joe-Liu parameter, face swapping and edge removal (ch. 7.3–7.4).
//!
//! Status: created by the foundation issue; the algorithms land with the tet mesh issue.
