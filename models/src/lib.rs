//! Learned models and the recorded scenes they are learned from.
//!
//! Empty until the structure-learning and scene-recording work lands: no model is shipped yet.
