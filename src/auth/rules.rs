//! The rule table: which role a request needs, from its method and matched route (the
//! route pattern, `/api/v1/horses/{id}`, not the path, so an id cannot change the answer).
//!
//! - Public: `/healthz`, `/readyz`, `/openapi.json`, `/docs…`, `/static/…`, `/favicon.ico`,
//!   `/login`, and `GET /logout` (it shows a sign-out button to a session, else sends the
//!   browser to `/login`). `/metrics` needs a viewer unless `--public-metrics`.
//! - Token management (`/api/v1/tokens…`, and web pages under `/tokens`): admin.
//! - Riders, their saved matches and sessions (`/api/v1/riders…`, and the pages under
//!   `/riders`): personal data, so editor for every method, reading and running a rider's
//!   match included; `DELETE` and a form posting to a route ending in `/delete`: admin.
//! - `GET`, `HEAD`, `OPTIONS`: viewer.
//! - `POST` that computes without storing anything (matching, the stateless model
//!   endpoints, the web match form) and `POST /logout`: viewer.
//! - `DELETE`, and a web form posting to a route ending in `/delete`: admin.
//! - Any other `POST`, `PATCH`, `PUT`: editor.
//! - A route that matched nothing (a 404 to come): viewer, so that an anonymous caller
//!   learns nothing about which paths exist beyond the public document; a signed-in
//!   caller gets the 404.
//!
//! A method a route does not take follows the method's rule, so an anonymous caller gets
//! 401 and a signed-in one who may use that method the 405.

use axum::http::Method;

use super::{AuthConfig, Role};

/// What a request needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// Anyone, signed in or not.
    Public,
    /// A caller with at least this role.
    Role(Role),
}

/// Routes anyone may call.
const PUBLIC: &[&str] = &[
    "/healthz",
    "/readyz",
    "/openapi.json",
    "/favicon.ico",
    "/login",
];

/// `POST` routes that only compute (nothing is stored): a viewer may call them.
const VIEWER_POSTS: &[&str] = &[
    "/api/v1/matches",
    "/api/v1/simulate",
    "/api/v1/fit",
    "/api/v1/inverse-dynamics",
    "/match",
    "/matches",
    "/logout",
];

/// Routes of rider data (riders, their saved matches and sessions), API and pages.
fn is_rider_route(route: &str) -> bool {
    ["/api/v1/riders", "/riders"].iter().any(|base| {
        route
            .strip_prefix(base)
            .is_some_and(|rest| rest.is_empty() || rest.starts_with('/'))
    })
}

/// The access `method route` needs; `route` is the matched route pattern (`None` when no
/// route matched).
pub fn required(method: &Method, route: Option<&str>, config: &AuthConfig) -> Access {
    let Some(route) = route else {
        return Access::Role(Role::Viewer);
    };
    let public = PUBLIC.contains(&route)
        || route == "/docs"
        || route.starts_with("/docs/")
        || route.starts_with("/static/")
        || (route == "/logout" && (method == Method::GET || method == Method::HEAD))
        || (route == "/metrics" && config.public_metrics);
    if public {
        return Access::Public;
    }
    if route == "/api/v1/tokens"
        || route.starts_with("/api/v1/tokens/")
        || route == "/tokens"
        || route.starts_with("/tokens/")
    {
        return Access::Role(Role::Admin);
    }
    if is_rider_route(route) {
        let deletes =
            *method == Method::DELETE || (*method == Method::POST && route.ends_with("/delete"));
        return Access::Role(if deletes { Role::Admin } else { Role::Editor });
    }
    let role = match *method {
        Method::GET | Method::HEAD | Method::OPTIONS => Role::Viewer,
        Method::DELETE => Role::Admin,
        Method::POST if VIEWER_POSTS.contains(&route) => Role::Viewer,
        Method::POST if route.ends_with("/delete") => Role::Admin,
        _ => Role::Editor,
    };
    Access::Role(role)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(method: Method, route: &str) -> Access {
        required(&method, Some(route), &AuthConfig::default())
    }

    #[test]
    fn the_table_reads_as_the_issue_says() {
        use Access::Public;
        const VIEWER: Access = Access::Role(Role::Viewer);
        const EDITOR: Access = Access::Role(Role::Editor);
        const ADMIN: Access = Access::Role(Role::Admin);
        let cases = [
            (Method::GET, "/healthz", Public),
            (Method::GET, "/readyz", Public),
            (Method::GET, "/openapi.json", Public),
            (Method::GET, "/docs/{*rest}", Public),
            (Method::GET, "/static/{*path}", Public),
            (Method::POST, "/login", Public),
            (Method::GET, "/logout", Public),
            (Method::POST, "/logout", VIEWER),
            (Method::GET, "/metrics", VIEWER),
            (Method::GET, "/api/v1/horses", VIEWER),
            (Method::HEAD, "/api/v1/horses/{id}", VIEWER),
            (Method::POST, "/api/v1/matches", VIEWER),
            (Method::POST, "/api/v1/fit", VIEWER),
            (Method::POST, "/match", VIEWER),
            (Method::POST, "/api/v1/horses", EDITOR),
            (Method::PATCH, "/api/v1/horses/{id}", EDITOR),
            (Method::POST, "/api/v1/horses/{id}/trials", EDITOR),
            (Method::POST, "/api/v1/trials/{id}/reprocess", EDITOR),
            (Method::POST, "/horses/new", EDITOR),
            (Method::PUT, "/api/v1/horses/{id}", EDITOR),
            (Method::DELETE, "/api/v1/horses/{id}", ADMIN),
            (Method::POST, "/horses/{id}/delete", ADMIN),
            (Method::GET, "/api/v1/tokens", ADMIN),
            (Method::POST, "/api/v1/tokens", ADMIN),
            (Method::DELETE, "/api/v1/tokens/{id}", ADMIN),
            (Method::GET, "/tokens", ADMIN),
            (Method::GET, "/api/v1/riders", EDITOR),
            (Method::GET, "/api/v1/riders/{id}", EDITOR),
            (Method::HEAD, "/api/v1/riders/{id}/sessions.csv", EDITOR),
            (Method::POST, "/api/v1/riders/{id}/matches", EDITOR),
            (Method::PATCH, "/api/v1/riders/{id}", EDITOR),
            (Method::DELETE, "/api/v1/riders/{id}", ADMIN),
            (Method::GET, "/riders", EDITOR),
            (Method::GET, "/riders/{id}/match", EDITOR),
            (Method::POST, "/riders/{id}/sessions", EDITOR),
            (Method::POST, "/riders/{id}/delete", ADMIN),
            (Method::GET, "/ridersx", VIEWER),
        ];
        for (m, r, want) in cases {
            assert_eq!(req(m.clone(), r), want, "{m} {r}");
        }
    }

    #[test]
    fn an_unmatched_route_needs_a_viewer() {
        let c = AuthConfig::default();
        assert_eq!(required(&Method::GET, None, &c), Access::Role(Role::Viewer));
        assert_eq!(
            required(&Method::DELETE, None, &c),
            Access::Role(Role::Viewer)
        );
    }

    #[test]
    fn metrics_can_be_made_public() {
        let c = AuthConfig {
            public_metrics: true,
            ..AuthConfig::default()
        };
        assert_eq!(required(&Method::GET, Some("/metrics"), &c), Access::Public);
    }
}
