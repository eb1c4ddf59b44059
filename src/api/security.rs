//! Access control in the OpenAPI document: the `bearer` security scheme, and for each
//! operation the rule table's answer ([`crate::auth::rules::required`]): public operations
//! require nothing (`security: []`), the others a bearer token, document 401 and 403, and
//! say which role they need.

use axum::http::Method;
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityRequirement, SecurityScheme};
use utoipa::openapi::{Content, OpenApi, Ref, RefOr, Response, ResponseBuilder};

use crate::auth::rules::{required, Access};
use crate::auth::AuthConfig;

/// The security scheme's name in the document.
pub const SCHEME: &str = "bearer";

fn problem(description: &str) -> RefOr<Response> {
    ResponseBuilder::new()
        .description(description)
        .content(
            crate::http::error::PROBLEM_JSON,
            Content::new(Some(Ref::from_schema_name("Problem"))),
        )
        .build()
        .into()
}

/// Add the scheme and each operation's requirement (under the default [`AuthConfig`]:
/// `/metrics` needs a viewer).
pub fn document(api: &mut OpenApi) {
    let config = AuthConfig::default();
    api.components.get_or_insert_with(Default::default).add_security_scheme(
        SCHEME,
        SecurityScheme::Http(
            HttpBuilder::new()
                .scheme(HttpAuthScheme::Bearer)
                .bearer_format("hb_ followed by 64 hex digits")
                .description(Some(
                    "A token from `horseback token create --role viewer|editor|admin --name N` or POST /api/v1/tokens. Roles nest: viewer (read, match, model endpoints) < editor (also create and change horses, upload and reprocess trials) < admin (also delete, manage tokens).",
                ))
                .build(),
        ),
    );
    for (path, item) in api.paths.paths.iter_mut() {
        let ops = [
            (Method::GET, &mut item.get),
            (Method::DELETE, &mut item.delete),
            (Method::POST, &mut item.post),
            (Method::PATCH, &mut item.patch),
            (Method::PUT, &mut item.put),
        ];
        for (method, op) in ops {
            let Some(op) = op.as_mut() else { continue };
            match required(&method, Some(path), &config) {
                Access::Public => op.security = Some(vec![SecurityRequirement::default()]),
                Access::Role(role) => {
                    op.security =
                        Some(vec![SecurityRequirement::new(SCHEME, Vec::<String>::new())]);
                    let note = format!("Needs the `{role}` role.");
                    op.description = Some(match op.description.take() {
                        Some(d) if !d.is_empty() => format!("{d}\n\n{note}"),
                        _ => note,
                    });
                    let r = &mut op.responses.responses;
                    r.entry("401".into()).or_insert_with(|| {
                        problem("No token, or one that is not valid (mistyped or revoked); `WWW-Authenticate: Bearer`")
                    });
                    r.entry("403".into()).or_insert_with(|| {
                        problem(&format!(
                            "The token's role is below `{role}` (the detail names the role needed)"
                        ))
                    });
                }
            }
        }
    }
}
