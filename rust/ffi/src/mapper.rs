//! The mapper handle: the range-aware OctoMap `nbv_mapper` builds from
//! point clouds, and its full serialisation for `octomap_full`.

use super::*;

/// An OctoMap built with the paper's range-aware insertion, for the
/// `nbv_mapper` node: the same function the simulator maps with.
pub struct NbvMapperHandle {
    mapper: nbv_octomap::RangeAwareMapper,
    tree: Mutex<OcTree>,
    data: Mutex<Vec<u8>>,
}

/// A new, empty map: resolution (m), mapping range (m; 7 for NBV and B7,
/// 3.5 for B3.5), reliable range (m, 3.5), ground height (m). NULL on bad
/// parameters (see nbv_last_error()).
#[no_mangle]
pub extern "C" fn nbv_mapper_new(
    resolution_m: f64,
    max_range_m: f64,
    reliable_range_m: f64,
    ground_z_m: f64,
) -> *mut NbvMapperHandle {
    let mut out: *mut NbvMapperHandle = std::ptr::null_mut();
    guarded(|| {
        let mapper = nbv_octomap::RangeAwareMapper {
            resolution_m,
            max_range_m,
            reliable_range_m,
            ground_z_m,
            ..Default::default()
        };
        match mapper.new_tree() {
            Ok(tree) => {
                out = Box::into_raw(Box::new(NbvMapperHandle {
                    mapper,
                    tree: Mutex::new(tree),
                    data: Mutex::new(Vec::new()),
                }));
                NbvStatus::Ok
            }
            Err(e) => fail(NbvStatus::InvalidArgument, e.to_string()),
        }
    });
    out
}

/// Destroys a map (NULL is ignored).
///
/// # Safety
/// `h` must be NULL or a handle from nbv_mapper_new(), not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn nbv_mapper_free(h: *mut NbvMapperHandle) {
    // SAFETY: forwarded from the caller.
    unsafe { free_handle(h) }
}

/// Inserts a cloud of `n` points (x, y, z triples in the map frame) seen
/// from `origin` (x, y, z of the sensor). On error the map is unchanged.
///
/// # Safety
/// `h` a live handle, `origin` 3 readable doubles, `xyz` NULL (with `n` 0)
/// or 3·n readable floats.
#[no_mangle]
pub unsafe extern "C" fn nbv_mapper_insert(
    h: *mut NbvMapperHandle,
    origin: *const f64,
    xyz: *const f32,
    n: usize,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: the caller passes a live handle or NULL.
        let h = match unsafe { handle_ref(h, "mapper") } {
            Ok(h) => h,
            Err(s) => return s,
        };
        if origin.is_null() || (xyz.is_null() && n > 0) {
            return fail(NbvStatus::InvalidArgument, "null origin or points");
        }
        // SAFETY: 3 doubles at origin, 3·n floats at xyz.
        let o = unsafe { [*origin, *origin.add(1), *origin.add(2)] };
        let pts: &[[f32; 3]] = if n == 0 {
            &[]
        } else {
            unsafe { std::slice::from_raw_parts(xyz.cast::<[f32; 3]>(), n) }
        };
        let mut tree = lock(&h.tree);
        match h.mapper.insert(&mut tree, o, pts) {
            Ok(_) => NbvStatus::Ok,
            Err(e) => fail(NbvStatus::InvalidArgument, e.to_string()),
        }
    })
}

/// The map as the `data` of a full octomap_msgs/Octomap (id "OcTree"):
/// `*bytes` stays valid until the next call on the handle.
///
/// # Safety
/// `h` a live handle, `bytes` and `len` writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_mapper_full_data(
    h: *mut NbvMapperHandle,
    bytes: *mut *const u8,
    len: *mut usize,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: the caller passes a live handle or NULL.
        let h = match unsafe { handle_ref(h, "mapper") } {
            Ok(h) => h,
            Err(s) => return s,
        };
        if bytes.is_null() || len.is_null() {
            return fail(NbvStatus::InvalidArgument, "null output pointers");
        }
        let data = match lock(&h.tree).full_data() {
            Ok(d) => d,
            Err(e) => return fail(NbvStatus::Internal, e.to_string()),
        };
        let mut buf = lock(&h.data);
        *buf = data;
        // SAFETY: writable out pointers; the buffer lives in the handle.
        unsafe {
            *bytes = buf.as_ptr();
            *len = buf.len();
        }
        NbvStatus::Ok
    })
}
