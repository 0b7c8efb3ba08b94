//! The evidence database (`.db` text) that the MLN classifier reads.
//!
//! Written here as plain text so that vision depends on no MLN crate. Items are `item1`,
//! `item2`, ... in segment order (left to right in the image); one true ground atom per line,
//! unknown atoms omitted; `//` comments say where it came from.

use std::fmt::Write;

/// The declarations of every predicate the evidence uses, as `.mln` text a model can include:
/// the items are the domain `item` (`item1`, `item2`, ... left to right), the scene the
/// domain `scene`.
pub const DECLARATIONS: &str = "\
// The predicates `mlnc perceive` writes (`mlnc perceive --print-declarations`).
// Items are item1, item2, ... left to right in the image.
// The scene the capture shows (with --scene NAME).
scene(scene)
// Shape predicates: a RANSAC fit's inlier share passes its threshold.
hasCylinder(item)
hasCircle(item)
hasSphere(item)
hasPlane(item)
// Two planar faces meet at a right angle (a box's front and top).
hasRightAngle(item)
// The camera sees inside it (a cup's far inner wall, a bowl's inside; not a closed can).
isOpen(item)
// Size predicates, in the support plane's frame: the footprint is at least 3 times longer
// than wide (isLong), at least 10 cm wide (isLarge), the top at least 8 cm above the table
// (isTall), the circle fitted to the outline (hasCircle) at least 9 cm in radius (isWide: a
// pot's, a pan's or a plate's rim, and a pen's nearly straight outline);
// the top at least 12 cm above it (isVeryTall: packaging standing upright, tall tins and
// bottles; not a cup or a bowl), the segment under 3.8 cm thick (isThin: a book or a plate
// lying flat; not a box lying flat), the fitted circle under 6 cm in radius (isNarrow: a cup,
// a can; not a bowl or a tub); the thresholds are perceive's size options.
isLong(item)
isLarge(item)
isTall(item)
isWide(item)
isVeryTall(item)
isThin(item)
isNarrow(item)
// a and b touch (points within 1.5 cm): pieces of one object, or objects resting on each
// other; written both ways.
samePart(item, item)
// a lies left of b in the image (isRightTo(b, a) is written with each).
isLeftTo(item, item)
isRightTo(item, item)
// a lies farther back across the table than b (higher in the image), not on top of it.
isAbove(item, item)
";

/// What an evidence database says about one scene.
#[derive(Debug, Clone, Default)]
pub struct Evidence {
    /// Number of items.
    pub items: usize,
    /// Shape predicates per item (0-based).
    pub shapes: Vec<Vec<&'static str>>,
    /// Size predicates per item (0-based); may be shorter than `items` (none hold).
    pub sizes: Vec<Vec<&'static str>>,
    /// `samePart(a, b)` pairs, `a < b` (0-based); both orders are written.
    pub same_part: Vec<(usize, usize)>,
    /// `isLeftTo(a, b)` pairs (0-based).
    pub left_of: Vec<(usize, usize)>,
    /// `isAbove(a, b)` pairs (0-based).
    pub above: Vec<(usize, usize)>,
    /// `scene(...)` argument, when given.
    pub scene: Option<String>,
}

/// The name of item `k` (0-based).
pub fn item_name(k: usize) -> String {
    format!("item{}", k + 1)
}

impl Evidence {
    /// The `.db` text; `source` goes into the header comment.
    pub fn to_db(&self, source: &str) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "// evidence from {source}: {} items, left to right",
            self.items
        );
        if let Some(sc) = &self.scene {
            let _ = writeln!(s, "scene({sc})");
        }
        for (k, preds) in self.shapes.iter().enumerate() {
            for p in preds {
                let _ = writeln!(s, "{p}({})", item_name(k));
            }
        }
        for (k, preds) in self.sizes.iter().enumerate() {
            for p in preds {
                let _ = writeln!(s, "{p}({})", item_name(k));
            }
        }
        for &(a, b) in &self.left_of {
            let _ = writeln!(s, "isLeftTo({}, {})", item_name(a), item_name(b));
        }
        for &(a, b) in &self.left_of {
            let _ = writeln!(s, "isRightTo({}, {})", item_name(b), item_name(a));
        }
        for &(a, b) in &self.above {
            let _ = writeln!(s, "isAbove({}, {})", item_name(a), item_name(b));
        }
        for &(a, b) in &self.same_part {
            let _ = writeln!(s, "samePart({}, {})", item_name(a), item_name(b));
            let _ = writeln!(s, "samePart({}, {})", item_name(b), item_name(a));
        }
        s
    }
}

/// Whether `s` can stand as a constant in a `.db` file (a name or a number).
pub fn is_constant(s: &str) -> bool {
    let mut c = s.chars();
    match c.next() {
        Some(f) if f.is_ascii_alphanumeric() || f == '_' => {
            c.all(|x| x.is_ascii_alphanumeric() || x == '_' || x == '-')
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_atoms_in_order() {
        let e = Evidence {
            items: 2,
            shapes: vec![vec!["hasCylinder"], vec![]],
            sizes: vec![vec![], vec!["isLong", "isTall"]],
            same_part: vec![(0, 1)],
            left_of: vec![(0, 1)],
            above: vec![(1, 0)],
            scene: Some("table".into()),
        };
        let db = e.to_db("x.pcd");
        let lines: Vec<&str> = db.lines().skip(1).collect();
        assert_eq!(
            lines,
            [
                "scene(table)",
                "hasCylinder(item1)",
                "isLong(item2)",
                "isTall(item2)",
                "isLeftTo(item1, item2)",
                "isRightTo(item2, item1)",
                "isAbove(item2, item1)",
                "samePart(item1, item2)",
                "samePart(item2, item1)"
            ]
        );
        assert!(is_constant("table") && !is_constant("a b") && !is_constant(""));
    }
}
