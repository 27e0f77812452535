//! The shipped `config/nbv_planner.yaml` against the core's parameter list:
//! every planner parameter is in it (so every one is documented where a
//! move_base user looks, and settable), every key in it is one the plugin
//! reads, its values are valid, and its grid settings are the defaults the
//! C ABI hands out.

use nbv_core::params::FieldKind;
use nbv_core::Params;
use nbv_octomap::GridExtraction;
use std::collections::BTreeMap;

/// Keys the plugin itself reads (not planner or grid parameters).
const PLUGIN_ONLY: &[&str] = &["use_costmap_obstacles", "map_topic", "robot_base_frame"];

/// The YAML's `key: value` lines, nested keys dotted (`camera.range_m`).
/// The file is flat apart from one level of tables, which is all this reads.
fn yaml_entries() -> BTreeMap<String, String> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/nbv_planner.yaml");
    let text = std::fs::read_to_string(path).expect("config/nbv_planner.yaml");
    let mut out = BTreeMap::new();
    let mut table: Option<String> = None;
    for line in text.lines() {
        let content = line.split('#').next().unwrap_or("").trim_end();
        if content.trim().is_empty() {
            continue;
        }
        let (key, value) = content.split_once(':').expect("a `key: value` line");
        let (key, value) = (key.trim(), value.trim());
        let nested = line.starts_with(' ');
        if !nested {
            table = None;
        }
        if value.is_empty() {
            table = Some(key.to_owned());
            continue;
        }
        let name = match (&table, nested) {
            (Some(t), true) => format!("{t}.{key}"),
            _ => key.to_owned(),
        };
        assert!(
            out.insert(name.clone(), value.to_owned()).is_none(),
            "{name} twice"
        );
    }
    out
}

#[test]
fn the_yaml_holds_every_planner_parameter_and_only_what_the_plugin_reads() {
    let yaml = yaml_entries();
    let fields = Params::fields();
    for f in &fields {
        assert!(
            yaml.contains_key(&f.name),
            "parameter `{}` is missing from config/nbv_planner.yaml",
            f.name
        );
    }
    let grid: Vec<String> = toml::Table::try_from(GridExtraction::default())
        .unwrap()
        .keys()
        .cloned()
        .collect();
    for key in yaml.keys() {
        assert!(
            fields.iter().any(|f| &f.name == key)
                || grid.contains(key)
                || PLUGIN_ONLY.contains(&key.as_str()),
            "config/nbv_planner.yaml sets `{key}`, which nothing reads"
        );
    }
    // The values are valid planner parameters (as TOML: strings quoted).
    let mut top = String::new();
    let mut tables: BTreeMap<&str, String> = BTreeMap::new();
    for f in &fields {
        let v = &yaml[&f.name];
        let v = if f.kind == FieldKind::String {
            format!("\"{v}\"")
        } else {
            v.clone()
        };
        match f.name.split_once('.') {
            Some((t, k)) => *tables.entry(t).or_default() += &format!("{k} = {v}\n"),
            None => top += &format!("{} = {v}\n", f.name),
        }
    }
    for (t, body) in tables {
        top += &format!("[{t}]\n{body}");
    }
    Params::from_toml(&top).unwrap_or_else(|e| panic!("config/nbv_planner.yaml: {e}"));
}

#[test]
fn the_yaml_grid_settings_are_the_defaults() {
    let yaml = yaml_entries();
    let defaults = toml::Table::try_from(GridExtraction::default()).unwrap();
    for (key, value) in &defaults {
        let v: f64 = yaml[key].parse().expect("a number");
        assert_eq!(
            toml::Value::Float(v),
            *value,
            "config/nbv_planner.yaml `{key}` differs from the C ABI's default"
        );
    }
}
