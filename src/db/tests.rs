//! The unit tests of [`super`] (`db/mod.rs`).

use super::*;

#[test]
fn timestamps_sort_as_text_in_time_order() {
    let a = OffsetDateTime::from_unix_timestamp(1_700_000_000).expect("valid");
    let b = a + time::Duration::milliseconds(1);
    let c = a + time::Duration::seconds(10);
    assert!(timestamp(a) < timestamp(b));
    assert!(timestamp(b) < timestamp(c));
    assert_eq!(timestamp(a), "2023-11-14T22:13:20.000Z");
}

#[test]
fn page_keeps_limit_and_points_next_at_its_last_item() {
    let p = Page::from_rows(vec![1, 2, 3], 2, |x| x.to_string());
    assert_eq!(p.items, vec![1, 2]);
    assert_eq!(p.next.as_deref(), Some("2"));
    let p = Page::from_rows(vec![1, 2], 2, |x| x.to_string());
    assert_eq!(p.next, None);
}
