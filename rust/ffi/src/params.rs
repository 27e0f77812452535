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
/// `camera/range_m`), the type of its value and its default as TOML text
/// (`2`, `7.0`, `"paper"`). The strings are static.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct NbvParamInfo {
    pub name: *const c_char,
    pub kind: NbvParamKind,
    pub default_toml: *const c_char,
}

/// The core's parameter list (`Params::fields`) as C strings, made once.
fn param_list() -> &'static [(CString, NbvParamKind, CString)] {
    static LIST: std::sync::OnceLock<Vec<(CString, NbvParamKind, CString)>> =
        std::sync::OnceLock::new();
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
        let Some((name, kind, default)) = list.get(index) else {
            return fail(
                NbvStatus::InvalidArgument,
                format!("parameter index {index} out of range (0..{})", list.len()),
            );
        };
        *info = NbvParamInfo {
            name: name.as_ptr(),
            kind: *kind,
            default_toml: default.as_ptr(),
        };
        NbvStatus::Ok
    })
}
