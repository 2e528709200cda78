//! # hexmesh — all-hex meshes from polycubes
//!
//! Will hold the uniform all-hex mesh of a polycube mapped back to the input surface, pillowing,
//! optimisation that maximises the minimum scaled Jacobian, and strongly balanced octree
//! volumetric T-meshes (thesis ch. 4.3, 5.3).
//!
//! Status: created by the foundation issue; the algorithms land with the hex mesh issue.
