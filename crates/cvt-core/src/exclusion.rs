//! Clusters that may not touch: the polycube rule of thesis 4.1–4.2.
//!
//! The polycube segmentation assigns every triangle to one of six axis directions, and a valid
//! polycube has no two charts of opposite directions sharing a boundary or a vertex. The
//! thesis enforces this inside the assignment step of both CVT and HBECVT: "if triangle T(i)
//! has any neighbouring triangle being assigned to the opposite direction cluster, transfer it
//! to one of other neighbouring clusters". With an [`Exclusion`] the engine does exactly that:
//! - a cluster whose *partner* is held by one of point i's contacts is not a candidate for i;
//! - a point whose current cluster became such a cluster moves to the nearest candidate held
//!   by one of its contacts (a "neighbouring cluster"), or failing that to the nearest
//!   candidate at all; with no candidate left it stays (and the caller's check reports it).
//!
//! Decisions read the labels of contacts, so the sweep is always Gauss–Seidel over a
//! colouring of the contact graph (joined with the edge-term neighbourhood): after a sweep no
//! point holds the partner of a contact's cluster unless it had no candidate.

use crate::error::{CvtError, invalid};
use crate::neighbourhood::{CsrNeighbourhood, Neighbourhood, greedy_colouring};

/// No partner.
pub const NO_PARTNER: u32 = u32::MAX;

/// How clusters are paired.
#[derive(Debug, Clone, PartialEq)]
pub enum Partners {
    /// Cluster k may not touch cluster `partner[k]` ([`NO_PARTNER`]: any). Must be symmetric.
    Fixed(Vec<u32>),
    /// Pairs recomputed from the generators before every sweep: the perfect matching of the
    /// clusters into pairs with the least total dot product of their generators — for unit
    /// normals, the most nearly opposite directions (an even number of clusters, at most 10).
    MostOpposite,
}

/// The exclusion rule: who a point's choice must respect, and which clusters pair up.
#[derive(Debug, Clone)]
pub struct Exclusion {
    /// Contacts of each point (e.g. the triangles sharing a vertex with it).
    pub contacts: CsrNeighbourhood,
    /// The pairing.
    pub partners: Partners,
}

impl Exclusion {
    /// Checks the rule against `n` points and `l` clusters.
    pub(crate) fn check(&self, n: usize, l: usize) -> Result<(), CvtError> {
        if self.contacts.len() != n {
            return Err(CvtError::SizeMismatch { what: "exclusion contacts", expected: n, got: self.contacts.len() });
        }
        match &self.partners {
            Partners::Fixed(p) => {
                if p.len() != l {
                    return Err(CvtError::SizeMismatch { what: "cluster partners", expected: l, got: p.len() });
                }
                for (k, &q) in p.iter().enumerate() {
                    if q != NO_PARTNER && (q as usize >= l || p[q as usize] as usize != k || q as usize == k) {
                        return Err(invalid("partners", format!("cluster {k}'s partner {q} is not a symmetric pair")));
                    }
                }
            }
            Partners::MostOpposite => {
                if !l.is_multiple_of(2) || l > 10 {
                    return Err(invalid(
                        "partners",
                        format!("most-opposite pairing needs an even number of clusters up to 10, got {l}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The partner of every cluster for the generators `gens` (`l × dim`).
    pub(crate) fn partners_for(&self, gens: &[f64], dim: usize, l: usize) -> Vec<u32> {
        match &self.partners {
            Partners::Fixed(p) => p.clone(),
            Partners::MostOpposite => opposite_pairs(gens, dim, l),
        }
    }
}

/// The perfect matching of `l` generators (`l` even) with the least total dot product, as a
/// partner list; ties go to the matching met first in lexicographic order.
pub fn opposite_pairs(gens: &[f64], dim: usize, l: usize) -> Vec<u32> {
    let dot = |a: usize, b: usize| -> f64 { (0..dim).map(|j| gens[a * dim + j] * gens[b * dim + j]).sum() };
    let mut best = (f64::INFINITY, vec![NO_PARTNER; l]);
    let mut cur = vec![NO_PARTNER; l];
    fn search(cur: &mut Vec<u32>, total: f64, best: &mut (f64, Vec<u32>), dot: &dyn Fn(usize, usize) -> f64) {
        let Some(a) = cur.iter().position(|&p| p == NO_PARTNER) else {
            if total < best.0 {
                *best = (total, cur.clone());
            }
            return;
        };
        for b in a + 1..cur.len() {
            if cur[b] == NO_PARTNER {
                cur[a] = b as u32;
                cur[b] = a as u32;
                search(cur, total + dot(a, b), best, dot);
                cur[a] = NO_PARTNER;
                cur[b] = NO_PARTNER;
            }
        }
    }
    search(&mut cur, 0.0, &mut best, &dot);
    best.1
}

/// A colouring of the union of the edge-term neighbourhood and the contacts: no two members
/// of a class are neighbours in either relation (greedy in index order, deterministic).
pub(crate) fn union_colouring(nbhd: &Neighbourhood, contacts: &CsrNeighbourhood, n: usize) -> Vec<Vec<u32>> {
    greedy_colouring(n, |i, see| {
        nbhd.for_each_neighbour(i, &mut *see);
        nbhd.for_each_dependent(i, &mut *see);
        contacts.row(i).iter().chain(contacts.rev_row(i)).for_each(|&j| see(j as usize));
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_normals_pair_with_their_opposites() {
        // +x, +y, −x, +z, −y, −z, slightly perturbed.
        let g = [1.0, 0.1, 0.0, 0.0, 1.0, 0.1, -1.0, 0.0, 0.1, 0.1, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.1, -1.0];
        assert_eq!(opposite_pairs(&g, 3, 6), vec![2, 4, 0, 5, 1, 3]);
    }

    #[test]
    fn colouring_separates_both_relations() {
        // A path 0-1-2-3 as contacts, and 0~2 in the neighbourhood.
        let contacts = CsrNeighbourhood::new(4, &[0, 1, 3, 5, 6], &[1, 0, 2, 1, 3, 2]).unwrap();
        let nb = Neighbourhood::csr(4, &[0, 1, 1, 2, 2], &[2, 0]).unwrap();
        let classes = union_colouring(&nb, &contacts, 4);
        let mut colour = [0; 4];
        for (c, class) in classes.iter().enumerate() {
            for &i in class {
                colour[i as usize] = c;
            }
        }
        for (a, b) in [(0, 1), (1, 2), (2, 3), (0, 2)] {
            assert_ne!(colour[a], colour[b], "{a} and {b}");
        }
    }

    #[test]
    fn asymmetric_partners_are_rejected() {
        let contacts = CsrNeighbourhood::new(2, &[0, 1, 2], &[1, 0]).unwrap();
        let ex = Exclusion { contacts, partners: Partners::Fixed(vec![1, 2, 0]) };
        assert!(ex.check(2, 3).is_err());
        let ex = Exclusion { partners: Partners::MostOpposite, ..ex };
        assert!(ex.check(2, 3).is_err());
        assert!(ex.check(2, 6).is_ok());
    }
}
