//! The printer: any [`Model`] back to `.mln` text.

use crate::model::{Dialect, Model};

pub(crate) fn print_model(model: &Model, dialect: Dialect) -> String {
    let _ = (model, dialect);
    String::new()
}
