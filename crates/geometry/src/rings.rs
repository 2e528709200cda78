//! k-ring neighbourhoods (placeholder)
