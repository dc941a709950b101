//! Studies: the paper's analysis and the optimiser comparison (DESIGN §10).
