//! Reads the doc comments of the parameter structs in `src/params.rs` into
//! `PARAM_DOCS` (dotted field name, first sentence), so that the parameter
//! list the C ABI exports carries the same one-line docs as the code.

use std::fmt::Write as _;

fn main() {
    println!("cargo:rerun-if-changed=src/params.rs");
    let text = std::fs::read_to_string("src/params.rs").expect("src/params.rs");
    // The structs and the table their fields sit under.
    let structs = [
        ("pub struct Params {", ""),
        ("pub struct CameraParams {", "camera."),
        ("pub struct PrimitiveParams {", "primitives."),
    ];
    let mut out = String::from("/// (dotted field name, first sentence of its doc comment)\n");
    out += "const PARAM_DOCS: &[(&str, &str)] = &[\n";
    for (head, prefix) in structs {
        let Some(start) = text.find(head) else {
            panic!("{head} not found in src/params.rs")
        };
        let body = &text[start + head.len()..];
        let body = &body[..body.find("\n}").unwrap_or(body.len())];
        let mut doc = String::new();
        for line in body.lines().map(str::trim) {
            if let Some(d) = line.strip_prefix("///") {
                doc.push_str(d.trim());
                doc.push(' ');
            } else if let Some(rest) = line.strip_prefix("pub ") {
                let name = rest.split(':').next().unwrap_or("").trim();
                let sentence = first_sentence(&doc);
                let _ = writeln!(
                    out,
                    "    ({:?}, {:?}),",
                    format!("{prefix}{name}"),
                    sentence
                );
                doc.clear();
            } else if !line.starts_with("#[") {
                doc.clear();
            }
        }
    }
    out += "];\n";
    let path = std::path::Path::new(&std::env::var("OUT_DIR").expect("set by cargo"))
        .join("param_docs.rs");
    std::fs::write(path, out).expect("writing param_docs.rs");
}

/// Up to the first ". " (or the end), the period kept.
fn first_sentence(doc: &str) -> String {
    let doc = doc.trim();
    match doc.find(". ") {
        Some(i) => doc[..=i].to_owned(),
        None => doc.to_owned(),
    }
}
