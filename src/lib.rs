//! cvtmesh facade
