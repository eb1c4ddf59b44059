//! The row reads and writes every table shares: a row by its key ([`optional_row`]), one
//! statement alone in a write transaction ([`write_one`]), a page of a list ([`Page`]) and
//! the counts by status ([`StatusCounts`]).

use sqlx::Any;

use super::{begin_write, Pool};

/// The row of `sql`, a query given `key` as `$1`, if any (a row by its id: each table's
/// `find`).
pub(crate) async fn optional_row<'q, T, K>(
    pool: &Pool,
    sql: &'q str,
    key: K,
) -> Result<Option<T>, sqlx::Error>
where
    T: for<'r> sqlx::FromRow<'r, sqlx::any::AnyRow> + Send + Unpin,
    K: 'q + Send + sqlx::Encode<'q, Any> + sqlx::Type<Any>,
{
    sqlx::query_as::<_, T>(sql)
        .bind(key)
        .fetch_optional(pool)
        .await
}

/// Run `sql`, a statement given `key` as `$1`, alone in a write transaction
/// ([`begin_write`]); whether it touched a row.
pub(crate) async fn write_one<'q, K>(pool: &Pool, sql: &'q str, key: K) -> Result<bool, sqlx::Error>
where
    K: 'q + Send + sqlx::Encode<'q, Any> + sqlx::Type<Any>,
{
    let mut tx = begin_write(pool).await?;
    let done = sqlx::query(sql).bind(key).execute(&mut *tx).await?;
    tx.commit().await?;
    Ok(done.rows_affected() > 0)
}

/// One page of a list: `next` is the last id of this page when more may follow.
#[derive(Debug, Clone, PartialEq)]
pub struct Page<T> {
    pub items: Vec<T>,
    pub next: Option<String>,
}

impl<T> Page<T> {
    /// Cut `rows` (fetched with `limit + 1`) to `limit`, the extra row saying whether there
    /// is a next page.
    pub(crate) fn from_rows(mut rows: Vec<T>, limit: u32, id: impl Fn(&T) -> String) -> Self {
        let more = rows.len() > limit as usize;
        rows.truncate(limit as usize);
        let next = if more { rows.last().map(id) } else { None };
        Page { items: rows, next }
    }

    /// Run `query`, whose last parameter is the `LIMIT`, for `limit + 1` rows, and cut them
    /// into a page ([`Page::from_rows`]).
    pub(crate) async fn fetch<'q>(
        pool: &Pool,
        query: sqlx::query::QueryAs<'q, Any, T, sqlx::any::AnyArguments<'q>>,
        limit: u32,
        id: impl Fn(&T) -> String,
    ) -> Result<Self, sqlx::Error>
    where
        T: for<'r> sqlx::FromRow<'r, sqlx::any::AnyRow> + Send + Unpin,
    {
        let rows = query.bind(i64::from(limit) + 1).fetch_all(pool).await?;
        Ok(Page::from_rows(rows, limit, id))
    }

    pub fn map<U>(self, f: impl FnMut(T) -> U) -> Page<U> {
        Page {
            items: self.items.into_iter().map(f).collect(),
            next: self.next,
        }
    }
}

/// Counts of trials (or jobs) by status.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StatusCounts {
    pub queued: i64,
    pub running: i64,
    pub done: i64,
    pub failed: i64,
}

from_row!(StatusCounts {
    queued,
    running,
    done,
    failed
});
