//! docs/model.md, "Parameters", against the defaults as the code defines
//! them (`shatter_host::defaults`): the page's table is the generated one,
//! so a default changed in its one definition fails here until the page
//! follows. `UPDATE_DOCS=1` rewrites the page's table instead.

use std::path::Path;

const OPEN: &str = "<!-- defaults -->\n";
const CLOSE: &str = "<!-- /defaults -->";

#[test]
fn the_parameter_table_of_the_model_page_is_the_code_s() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/model.md");
    let text = std::fs::read_to_string(&path).expect("docs/model.md is readable");
    let start = text.find(OPEN).expect("docs/model.md has a `<!-- defaults -->` marker") + OPEN.len();
    let end = start + text[start..].find(CLOSE).expect("the defaults marker is closed");
    let want = shatter_host::defaults::markdown() + "\n";
    if text[start..end] == want {
        return;
    }
    if std::env::var("UPDATE_DOCS").as_deref() == Ok("1") {
        std::fs::write(&path, format!("{}{want}{}", &text[..start], &text[end..])).expect("docs/model.md is writable");
        return;
    }
    panic!(
        "docs/model.md, \"Parameters\", differs from `shatter defaults`; run \
         `UPDATE_DOCS=1 cargo test -p shatter-host --test integration doc_defaults::`.\nin the doc:\n{}\ngenerated:\n{want}",
        &text[start..end]
    );
}
