//! The CPU device and seeded weight initialisation: burn's device RNG is global to the
//! process, so seeding and drawing the initial weights happen under one lock.

use burn::module::Module;
use burn::prelude::*;

/// burn's device RNG is global to the process; [`seeded_init`] holds this lock between
/// seeding it and drawing the initial weights.
static DEVICE_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Reads every float parameter once, which draws the lazily initialised ones.
struct Materialise;

impl burn::module::ModuleVisitor for Materialise {
    fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<Tensor<D>>) {
        let _ = param.val();
    }
}

/// Seeds burn's process-global device RNG with `seed`, builds the model with `init` and
/// draws all its initial weights, while no other training in the process can seed or
/// draw from that RNG. burn initialises parameters lazily, on first use, so without the
/// explicit draw here the weights would be drawn during the first forward pass, outside
/// any lock, interleaved with other threads' draws. Concurrent trainings (test threads,
/// the EGNN baseline beside the refined model, ablation jobs) thus each see only their
/// own seed. Every model initialisation in this workspace goes through here, also those
/// whose weights a checkpoint then replaces (their draws would otherwise advance the RNG
/// between another thread's seeding and drawing).
pub fn seeded_init<M: Module>(device: &Device, seed: u64, init: impl FnOnce() -> M) -> M {
    let _guard = DEVICE_RNG.lock().unwrap_or_else(|e| e.into_inner());
    device.seed(seed);
    let model = init();
    model.visit(&mut Materialise);
    model
}

/// The CPU device used for training and inference (burn's pure-Rust flex backend).
///
/// The first call also applies [`keep_freed_memory`].
pub fn device() -> Device {
    keep_freed_memory();
    Device::flex()
}

/// Makes glibc's `malloc` keep freed blocks of up to 32 MiB for reuse instead of returning
/// them to the kernel (Linux with glibc only; elsewhere, and after the first call, it does
/// nothing).
///
/// Every new flex tensor buffer is a fresh allocation (a matmul output of `[E, 64]` is
/// 7 MB at N = 1 000), and by default glibc serves blocks that size with `mmap` or trims
/// them off the heap top once freed, so each training step would fault its activations
/// in again. `M_MMAP_THRESHOLD` = 32 MiB (glibc's maximum) serves them from the heap and
/// `M_TRIM_THRESHOLD` = 1 GiB keeps the freed heap mapped; `M_MMAP_MAX` = 0 does the same
/// for blocks above 32 MiB (a tile's `[E, 64]` activations are about 100 MB), which were
/// mapped and unmapped on every use: training a 10⁵-particle snapshot in tiles spent about
/// a fifth of its time in page faults before. The price is that the process keeps up to
/// 1 GiB of freed memory for reuse rather than handing it back.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            unsafe extern "C" {
                fn mallopt(param: i32, value: i32) -> i32;
            }
            const M_TRIM_THRESHOLD: i32 = -1;
            const M_MMAP_THRESHOLD: i32 = -3;
            const M_MMAP_MAX: i32 = -4;
            // SAFETY: mallopt only changes glibc allocator parameters; both values are in
            // the documented ranges. A zero return (rejected value) leaves the defaults.
            unsafe {
                mallopt(M_MMAP_THRESHOLD, 32 << 20);
                mallopt(M_TRIM_THRESHOLD, 1 << 30);
                mallopt(M_MMAP_MAX, 0);
            }
        });
    }
}
