//! Segment sequence listing on hand-made label images: small pictures whose relations can be
//! read off by eye (side by side, one behind the other, one between two pieces of another).

use vision::relations::{RelationParams, count_pairs, relations, sequence_list};

/// Parses a picture: one text row per image row, `.` background, digits segment ids + 1.
fn image(rows: &[&str]) -> (Vec<u32>, usize, usize) {
    let w = rows[0].len();
    let mut v = Vec::new();
    for r in rows {
        assert_eq!(r.len(), w);
        v.extend(r.chars().map(|c| c.to_digit(10).unwrap_or(0)));
    }
    (v, w, rows.len())
}

fn params() -> RelationParams {
    RelationParams {
        max_gap: 3,
        min_ratio: 0.0001,
        shape_filter: false,
    }
}

#[test]
fn sequence_1_3_2_gives_left_of_1_3_and_3_2_only() {
    let (img, w, h) = image(&["11.33.22", "11.33.22", "11.33.22"]);
    let list = sequence_list(&img, w, h, true, 3);
    assert_eq!(list.get(&vec![1, 3, 2]), Some(&3), "L((1,3,2)) = 3 rows");
    let r = relations(&img, w, h, &[true; 3], &params());
    // Segment ids are 0-based in the result: 1 -> 0, 2 -> 1, 3 -> 2.
    let pairs: Vec<(usize, usize)> = r.left_of.iter().map(|x| (x.0, x.1)).collect();
    assert_eq!(
        pairs,
        vec![(0, 2), (2, 1)],
        "isLeftTo(1,3), isLeftTo(3,2), not (1,2)"
    );
    assert!(r.above.is_empty());
}

#[test]
fn a_segment_occurring_twice_overlaps_the_ones_between() {
    let (img, w, h) = image(&["111222111", "111222111", "111111111"]);
    let list = sequence_list(&img, w, h, true, 3);
    assert_eq!(list.get(&vec![1, 2, 1]), Some(&2));
    let (c, overlaps) = count_pairs(&list);
    assert_eq!(overlaps, vec![(1, 2)], "2 lies inside 1");
    assert!(c.is_empty(), "no left/right order between 1 and 2: {c:?}");
    let r = relations(&img, w, h, &[true; 2], &params());
    assert!(r.left_of.is_empty());
    assert_eq!(r.overlaps, vec![(0, 1)]);
    // Columns: 2 sits above part of 1 (1 below it), so isAbove(2, 1).
    let pairs: Vec<(usize, usize)> = r.above.iter().map(|x| (x.0, x.1)).collect();
    assert_eq!(pairs, vec![(1, 0)]);
}

#[test]
fn columns_give_is_above_and_gaps_are_bridged_up_to_the_threshold() {
    let (img, w, h) = image(&[
        "1.", "1.", "..", "..", "2.", "2.", "..", "..", "..", "..", "3.",
    ]);
    let mut p = params();
    p.max_gap = 2;
    let r = relations(&img, w, h, &[true; 3], &p);
    let pairs: Vec<(usize, usize)> = r.above.iter().map(|x| (x.0, x.1)).collect();
    assert_eq!(pairs, vec![(0, 1)], "gap of 4 to segment 3 is not bridged");
    p.max_gap = 4;
    let r = relations(&img, w, h, &[true; 3], &p);
    let pairs: Vec<(usize, usize)> = r.above.iter().map(|x| (x.0, x.1)).collect();
    assert_eq!(pairs, vec![(0, 1), (1, 2)]);
}

#[test]
fn counters_are_normalised_by_the_smaller_segment() {
    // Big 1 (4 rows x 4) left of small 2 (1 row x 2): C(1,2) = 1, min size 2 -> N = 0.5.
    let (img, w, h) = image(&["1111.22", "1111...", "1111...", "1111..."]);
    let mut p = params();
    p.min_ratio = 0.5;
    let r = relations(&img, w, h, &[true; 2], &p);
    assert_eq!(r.left_of.len(), 1);
    assert!((r.left_of[0].2 - 0.5).abs() < 1e-12);
    p.min_ratio = 0.51;
    assert!(relations(&img, w, h, &[true; 2], &p).left_of.is_empty());
}

#[test]
fn shape_filter_keeps_relations_towards_shaped_segments() {
    // A knife (1, no shape) left of a plate (2, has a shape).
    let (img, w, h) = image(&["1.222", "1.222"]);
    let mut p = params();
    p.shape_filter = true;
    let r = relations(&img, w, h, &[false, true], &p);
    assert_eq!(
        r.left_of.iter().map(|x| (x.0, x.1)).collect::<Vec<_>>(),
        vec![(0, 1)]
    );
    let r = relations(&img, w, h, &[true, false], &p);
    assert!(r.left_of.is_empty(), "towards the shapeless knife: dropped");
}
