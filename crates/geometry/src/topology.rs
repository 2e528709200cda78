//! PLACEHOLDER (skeleton branch only)
use crate::{Result, TriMesh};
/// Derived topology.
pub struct Topology;
impl Topology {
    /// Derive.
    pub fn new(_m: &TriMesh) -> Result<Topology> { Ok(Topology) }
    /// χ
    pub fn euler_characteristic(&self) -> i64 { 2 }
    /// g
    pub fn genus(&self) -> Option<i64> { Some(0) }
    /// closed
    pub fn is_closed(&self) -> bool { true }
    /// oriented
    pub fn is_oriented(&self) -> bool { true }
}
