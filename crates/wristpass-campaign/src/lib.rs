//! Evaluation campaign (paper Sec. IV).
