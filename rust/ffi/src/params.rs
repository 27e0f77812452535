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
}

/// One entry of the list: name, kind, default, range, doc.
type ParamEntry = (CString, NbvParamKind, CString, CString, CString);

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
        let Some((name, kind, default, range, doc)) = list.get(index) else {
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
        };
        NbvStatus::Ok
    })
}
