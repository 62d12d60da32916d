//! The archive's records on every backend: tokens, pushed sessions, the outbox.

use chrono::TimeDelta;

use super::at;
use crate::storage::{DATABASE_FILE, SqliteStorage, Storage, StorageError};

on_every_backend!(
    archive_tokens_are_one_per_name_revocable_and_found_by_hash,
    pushed_sessions_are_kept_once_per_uuid,
    the_outbox_delivers_in_order_with_retries,
);

async fn archive_tokens_are_one_per_name_revocable_and_found_by_hash(storage: &dyn Storage) {
    storage
        .add_archive_token("LAQ", "hash-laq", at(0))
        .await
        .expect("add");
    storage
        .add_archive_token("DUR", "hash-dur", at(1))
        .await
        .expect("add");
    let err = storage
        .add_archive_token("LAQ", "hash-other", at(2))
        .await
        .expect_err("one per name");
    assert!(
        matches!(err, StorageError::TokenExists(ref n) if n == "LAQ"),
        "{err}"
    );
    assert_eq!(
        storage
            .archive_token_owner("hash-laq")
            .await
            .expect("owner")
            .as_deref(),
        Some("LAQ")
    );
    assert_eq!(
        storage.archive_token_owner("nothing").await.expect("owner"),
        None
    );
    assert!(
        storage
            .revoke_archive_token("LAQ", at(10))
            .await
            .expect("revoke")
    );
    assert!(
        !storage
            .revoke_archive_token("LAQ", at(11))
            .await
            .expect("again")
    );
    assert!(
        !storage
            .revoke_archive_token("XYZ", at(11))
            .await
            .expect("unknown")
    );
    assert_eq!(
        storage
            .archive_token_owner("hash-laq")
            .await
            .expect("owner"),
        None
    );
    let list = storage.list_archive_tokens().await.expect("list");
    let names: Vec<&str> = list.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["DUR", "LAQ"]);
    assert_eq!(list[1].revoked, Some(at(10)));
    assert_eq!(list[0].revoked, None);
    assert_eq!(list[0].created, at(1));
}

async fn pushed_sessions_are_kept_once_per_uuid(storage: &dyn Storage) {
    let uuid = "0d1e2f30-0000-4000-8000-000000000001";
    assert!(
        storage
            .save_archived_calibration(uuid, "LAQ", Some(22), r#"{"id": 4}"#, at(0))
            .await
            .expect("save")
    );
    assert!(
        !storage
            .save_archived_calibration(uuid, "LAQ", Some(22), r#"{"id": 4}"#, at(5))
            .await
            .expect("again")
    );
    let kept = storage.archived_calibrations_of(22).await.expect("list");
    assert_eq!(kept, [("LAQ".to_string(), r#"{"id": 4}"#.to_string())]);
    assert!(
        storage
            .archived_calibrations_of(23)
            .await
            .expect("list")
            .is_empty()
    );
}

async fn the_outbox_delivers_in_order_with_retries(storage: &dyn Storage) {
    assert!(
        storage
            .enqueue_outbox("a", "{\"n\":1}", at(0))
            .await
            .expect("enqueue")
    );
    assert!(
        storage
            .enqueue_outbox("b", "{\"n\":2}", at(1))
            .await
            .expect("enqueue")
    );
    assert!(
        !storage
            .enqueue_outbox("a", "{\"n\":1}", at(2))
            .await
            .expect("same uuid")
    );
    let status = storage.outbox_status().await.expect("status");
    assert_eq!((status.pending, status.delivered), (2, 0));
    // The oldest first; a failure puts it off, and nothing overtakes it before it is due.
    let first = storage
        .next_outbox(at(3))
        .await
        .expect("next")
        .expect("an item");
    assert_eq!((first.uuid.as_str(), first.attempts), ("a", 0));
    storage
        .outbox_failed(
            first.seq,
            "the archive cannot be reached",
            at(3) + TimeDelta::seconds(4),
        )
        .await
        .expect("failed");
    let status = storage.outbox_status().await.expect("status");
    assert_eq!(
        status.last_error.as_deref(),
        Some("the archive cannot be reached")
    );
    let waiting = storage.next_outbox(at(4)).await.expect("next");
    assert_eq!(
        waiting.map(|e| e.uuid),
        Some("b".to_string()),
        "b is due, a is not"
    );
    let again = storage
        .next_outbox(at(3) + TimeDelta::seconds(5))
        .await
        .expect("next")
        .expect("a is due again");
    assert_eq!(
        (again.uuid.as_str(), again.attempts, again.payload.as_str()),
        ("a", 1, "{\"n\":1}")
    );
    storage
        .outbox_delivered(again.seq, at(9))
        .await
        .expect("delivered");
    let next = storage.next_outbox(at(10)).await.expect("next").expect("b");
    assert_eq!(next.uuid, "b");
    storage
        .outbox_delivered(next.seq, at(11))
        .await
        .expect("delivered");
    assert_eq!(storage.next_outbox(at(12)).await.expect("next"), None);
    let status = storage.outbox_status().await.expect("status");
    assert_eq!((status.pending, status.delivered), (0, 2));
    assert_eq!(status.last_error, None);
    assert_eq!(status.last_delivery, Some(at(11)));
}
