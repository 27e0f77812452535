//! The planner's parameter list, as the core defines it.

use super::*;

/// The type of a planner parameter's value.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NbvParamKind {
    Number = 0,
    Integer = 1,
    Boolean = 2,
    String = 3,
}

/// One planner parameter: its name on the parameter server (`c_n`,
/// `camera/range_m`), the type of its value, its default as TOML text
/// (`2`, `7.0`, `"paper"`), the values it may take (`[0, 1]`,
/// `(0, r_rrt_m]`; "" for booleans, strings and the seed) and its one-line
/// documentation. The strings are static.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct NbvParamInfo {
    pub name: *const c_char,
    pub kind: NbvParamKind,
    pub default_toml: *const c_char,
    pub range: *const c_char,
    pub doc: *const c_char,
    /// The numbers a slider may span (NaN for booleans, strings and the
    /// seed): the range with field-set ends widened to that field's own.
    pub min: f64,
    pub max: f64,
}

/// One entry of the list: name, kind, default, range, doc, slider bounds.
type ParamEntry = (CString, NbvParamKind, CString, CString, CString, (f64, f64));

/// The core's parameter list (`Params::fields`) as C strings, made once.
fn param_list() -> &'static [ParamEntry] {
    static LIST: std::sync::OnceLock<Vec<ParamEntry>> = std::sync::OnceLock::new();
    LIST.get_or_init(|| {
        nbv_core::Params::fields()
            .into_iter()
            .filter_map(|f| {
                let kind = match f.kind {
                    FieldKind::Number => NbvParamKind::Number,
                    FieldKind::Integer => NbvParamKind::Integer,
                    FieldKind::Boolean => NbvParamKind::Boolean,
                    FieldKind::String => NbvParamKind::String,
                };
                Some((
                    CString::new(f.name.replace('.', "/")).ok()?,
                    kind,
                    CString::new(f.default).ok()?,
                    CString::new(f.range.unwrap_or_default()).ok()?,
                    CString::new(f.doc).ok()?,
                    f.bounds.unwrap_or((f64::NAN, f64::NAN)),
                ))
            })
            .collect()
    })
}

/// How many planner parameters there are: every field of the core's
/// parameter struct, so a caller that reads them all by this list never
/// misses a new one.
#[no_mangle]
pub extern "C" fn nbv_param_count() -> usize {
    catch_unwind(|| param_list().len()).unwrap_or(0)
}

/// Parameter `index` (0 ≤ index < nbv_param_count()).
///
/// # Safety
/// `info` must be writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_info(index: usize, info: *mut NbvParamInfo) -> NbvStatus {
    guarded(|| {
        // SAFETY: the caller passes a writable pointer or NULL.
        let Some(info) = (unsafe { info.as_mut() }) else {
            return fail(NbvStatus::InvalidArgument, "null output pointer");
        };
        let list = param_list();
        let Some((name, kind, default, range, doc, (min, max))) = list.get(index) else {
            return fail(
                NbvStatus::InvalidArgument,
                format!("parameter index {index} out of range (0..{})", list.len()),
            );
        };
        *info = NbvParamInfo {
            name: name.as_ptr(),
            kind: *kind,
            default_toml: default.as_ptr(),
            range: range.as_ptr(),
            doc: doc.as_ptr(),
            min: *min,
            max: *max,
        };
        NbvStatus::Ok
    })
}

/// Planner parameters being collected by name and type (the plugin's ROS
/// parameters, a reconfiguration), checked as a whole by
/// nbv_param_set_resolve() and turned into a planner by
/// nbv_planner_new_from_set(). Opaque.
#[derive(Debug, Clone, Default)]
pub struct NbvParamSet {
    set: ParamSet,
    /// Refused when set (unknown name, wrong type), then by resolve.
    refused: Vec<ParamError>,
    /// The last resolve's problems (refused ones first) and the parameters
    /// it produced, as C strings for the caller.
    problems: Vec<(CString, CString)>,
    toml: CString,
    /// Every parameter's resolved value, in nbv_param_info()'s order, and
    /// as text.
    values: Vec<(NbvParamKind, ParamValue)>,
    texts: Vec<CString>,
}

/// A new, empty set (the paper's parameters). Free with nbv_param_set_free().
#[no_mangle]
pub extern "C" fn nbv_param_set_new() -> *mut NbvParamSet {
    catch_unwind(|| Box::into_raw(Box::default())).unwrap_or(std::ptr::null_mut())
}

/// A copy of `s` (NULL on a NULL `s`).
///
/// # Safety
/// `s` must be NULL or a live set.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_set_clone(s: *const NbvParamSet) -> *mut NbvParamSet {
    // SAFETY: forwarded from the caller.
    let Some(s) = (unsafe { s.as_ref() }) else {
        return std::ptr::null_mut();
    };
    catch_unwind(AssertUnwindSafe(|| Box::into_raw(Box::new(s.clone()))))
        .unwrap_or(std::ptr::null_mut())
}

/// Destroys a set (NULL is ignored).
///
/// # Safety
/// `s` must be NULL or a set from nbv_param_set_new(), not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_set_free(s: *mut NbvParamSet) {
    // SAFETY: forwarded from the caller.
    unsafe { free_handle(s) }
}

/// Sets one parameter; `name` as nbv_param_info() spells it
/// (`camera/range_m`). An unknown name or a value of the wrong type is
/// refused with `InvalidArgument` (nbv_last_error() says why) and kept in
/// the problems nbv_param_set_resolve() counts.
///
/// # Safety
/// `s` a live set, `name` a NUL-terminated string.
unsafe fn set_value(s: *mut NbvParamSet, name: *const c_char, value: ParamValue) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let s = match unsafe { handle_mut(s, "parameter set") } {
            Ok(s) => s,
            Err(st) => return st,
        };
        // SAFETY: forwarded from the caller.
        let name = match unsafe { opt_str(name) } {
            Ok(Some(n)) => n,
            Ok(None) => return fail(NbvStatus::InvalidArgument, "null parameter name"),
            Err(st) => return st,
        };
        match s.set.set(name, value) {
            Ok(()) => NbvStatus::Ok,
            Err(e) => {
                let msg = e.to_string();
                s.refused.retain(|r| r.field != e.field);
                s.refused.push(e);
                fail(NbvStatus::InvalidArgument, msg)
            }
        }
    })
}

/// A number (a float parameter).
///
/// # Safety
/// See set_value: `s` a live set, `name` a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_set_number(
    s: *mut NbvParamSet,
    name: *const c_char,
    value: f64,
) -> NbvStatus {
    // SAFETY: forwarded from the caller.
    unsafe { set_value(s, name, ParamValue::Number(value)) }
}

/// An integer (also accepted for a float parameter).
///
/// # Safety
/// `s` a live set, `name` a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_set_integer(
    s: *mut NbvParamSet,
    name: *const c_char,
    value: i64,
) -> NbvStatus {
    // SAFETY: forwarded from the caller.
    unsafe { set_value(s, name, ParamValue::Integer(value)) }
}

/// A boolean.
///
/// # Safety
/// `s` a live set, `name` a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_set_boolean(
    s: *mut NbvParamSet,
    name: *const c_char,
    value: bool,
) -> NbvStatus {
    // SAFETY: forwarded from the caller.
    unsafe { set_value(s, name, ParamValue::Boolean(value)) }
}

/// A string (`variant`; the seed as decimal digits, for the whole u64 range).
///
/// # Safety
/// `s` a live set, `name` and `value` NUL-terminated strings.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_set_string(
    s: *mut NbvParamSet,
    name: *const c_char,
    value: *const c_char,
) -> NbvStatus {
    // SAFETY: forwarded from the caller.
    let value = match unsafe { opt_str(value) } {
        Ok(Some(v)) => v.to_owned(),
        Ok(None) => return fail(NbvStatus::InvalidArgument, "null parameter value"),
        Err(st) => return st,
    };
    // SAFETY: forwarded from the caller.
    unsafe { set_value(s, name, ParamValue::String(value)) }
}

impl NbvParamSet {
    fn resolve(&mut self) -> nbv_core::Params {
        let (params, problems) = self.set.resolve();
        let c = |t: &str| CString::new(t.replace('\0', " ")).unwrap_or_default();
        self.problems = self
            .refused
            .iter()
            .chain(&problems)
            .map(|e| (c(&e.field.replace('.', "/")), c(&e.reason)))
            .collect();
        self.toml = c(&params.to_toml());
        self.values = param_list()
            .iter()
            .map(|(name, kind, ..)| {
                let name = name.to_string_lossy().replace('/', ".");
                (*kind, params.value(&name).unwrap_or(ParamValue::Integer(0)))
            })
            .collect();
        self.texts = self
            .values
            .iter()
            .map(|(_, v)| {
                c(&match v {
                    ParamValue::Number(x) => format!("{x}"),
                    ParamValue::Integer(i) => format!("{i}"),
                    ParamValue::Boolean(b) => format!("{b}"),
                    ParamValue::String(t) => t.clone(),
                })
            })
            .collect();
        params
    }
}

/// Checks the set as a whole (ranges that depend on other parameters
/// included) and returns how many entries are refused — each left at its
/// default, every other entry applied; read them with
/// nbv_param_set_problem(). 0 for a NULL set.
///
/// # Safety
/// `s` must be NULL or a live set.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_set_resolve(s: *mut NbvParamSet) -> usize {
    // SAFETY: forwarded from the caller.
    let Some(s) = (unsafe { s.as_mut() }) else {
        return 0;
    };
    catch_unwind(AssertUnwindSafe(|| {
        s.resolve();
        s.problems.len()
    }))
    .unwrap_or(0)
}

/// Problem `index` of the last nbv_param_set_resolve(): the parameter's
/// name and why it was refused (static until the set changes or is freed).
///
/// # Safety
/// `s` a live set; `name` and `reason` writable or NULL.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_set_problem(
    s: *const NbvParamSet,
    index: usize,
    name: *mut *const c_char,
    reason: *mut *const c_char,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let s = match unsafe { handle_ref(s, "parameter set") } {
            Ok(s) => s,
            Err(st) => return st,
        };
        let Some((n, r)) = s.problems.get(index) else {
            return fail(
                NbvStatus::InvalidArgument,
                format!(
                    "problem index {index} out of range (0..{})",
                    s.problems.len()
                ),
            );
        };
        // SAFETY: the caller passes writable pointers or NULL.
        unsafe {
            if let Some(out) = name.as_mut() {
                *out = n.as_ptr();
            }
            if let Some(out) = reason.as_mut() {
                *out = r.as_ptr();
            }
        }
        NbvStatus::Ok
    })
}

/// The parameters the last nbv_param_set_resolve() produced, as a TOML
/// document ("" before the first): what a planner made from the set runs
/// with (the plugin's `effective_params`).
///
/// # Safety
/// `s` must be NULL or a live set.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_set_toml(s: *const NbvParamSet) -> *const c_char {
    // SAFETY: forwarded from the caller.
    unsafe { s.as_ref() }.map_or(c"".as_ptr(), |s| s.toml.as_ptr())
}

/// A parameter's value read back (nbv_param_set_value()): `kind` says
/// which field holds it; `text` is the value as text for every kind
/// (decimal digits for the seed, which may exceed an int64).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct NbvParamValue {
    pub kind: NbvParamKind,
    pub number: f64,
    pub integer: i64,
    pub boolean: bool,
    pub text: *const c_char,
}

/// The value parameter `index` (of nbv_param_info()) has after the last
/// nbv_param_set_resolve(): the set's, or the default. `text` stays valid
/// until the set is resolved again or freed.
///
/// # Safety
/// `s` a live set, `out` writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_set_value(
    s: *const NbvParamSet,
    index: usize,
    out: *mut NbvParamValue,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let s = match unsafe { handle_ref(s, "parameter set") } {
            Ok(s) => s,
            Err(st) => return st,
        };
        // SAFETY: the caller passes a writable pointer or NULL.
        let Some(out) = (unsafe { out.as_mut() }) else {
            return fail(NbvStatus::InvalidArgument, "null output pointer");
        };
        let Some(((kind, value), text)) = s.values.get(index).zip(s.texts.get(index)) else {
            return fail(
                NbvStatus::InvalidArgument,
                format!("parameter index {index} out of range, or the set not resolved"),
            );
        };
        *out = NbvParamValue {
            kind: *kind,
            number: match value {
                ParamValue::Number(v) => *v,
                ParamValue::Integer(i) => *i as f64,
                _ => 0.0,
            },
            integer: match value {
                ParamValue::Integer(i) => *i,
                _ => 0,
            },
            boolean: matches!(value, ParamValue::Boolean(true)),
            text: text.as_ptr(),
        };
        NbvStatus::Ok
    })
}

/// The time budget (ms) the plugins give a call when `time_budget_ms` is
/// not set.
#[no_mangle]
pub extern "C" fn nbv_plugin_time_budget_ms() -> f64 {
    nbv_core::params::PLUGIN_TIME_BUDGET_MS
}

/// The resolved parameters of `s` (resolving it first).
pub(crate) fn resolved(s: &mut NbvParamSet) -> nbv_core::Params {
    s.resolve()
}
