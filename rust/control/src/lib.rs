//! Whole-body controller: the stack of tasks and contacts turned into a
//! hierarchical QP of inverse dynamics (Saab et al., T-RO 2013).
