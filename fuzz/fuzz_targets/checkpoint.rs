//! The checkpoint loader. A real checkpoint is made once per process (one epoch on the
//! tiny scene's recorded data); each input replaces one of its files: the first byte
//! picks which, the rest is the file.
#![no_main]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use activeforce_fuzz::{init, one_line, scratch_dir};
use egnn::data::Split;
use egnn::train::{Checkpoint, TrainOptions, TrainingConfig, device, train};
use libfuzzer_sys::fuzz_target;

/// The checkpoint's files a loader reads, relative to its folder (`{epoch}` is the
/// newest epoch's folder).
const FILES: [&str; 7] = [
    "latest",
    "config.json",
    "scaling.json",
    "split.json",
    "{epoch}/state.json",
    "{epoch}/best.bpk",
    "{epoch}/optimizer.bin",
];

/// The checkpoint folder and the original bytes of each of [`FILES`].
fn template() -> &'static (PathBuf, Vec<(PathBuf, Vec<u8>)>) {
    static T: OnceLock<(PathBuf, Vec<(PathBuf, Vec<u8>)>)> = OnceLock::new();
    T.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let scene = shared::Scene::load(root.join("data/scenes/tiny.toml")).expect("tiny scene");
        let data = egnn::Dataset::load(&root.join("data/fixtures/egnn")).expect("egnn fixture").snapshots;
        let split = Split::from_scene(&scene, data.len()).expect("split");
        let cfg = TrainingConfig::from_scene(&scene).with_epochs(1).with_batch_size(1);
        let dir = scratch_dir().join("checkpoint");
        let opts = TrainOptions { checkpoint_dir: Some(dir.clone()), resume: false };
        train(&data, &split, &cfg, &opts, &mut |_| {}).expect("training one epoch");
        let epoch = std::fs::read_to_string(dir.join("latest")).expect("latest").trim().to_string();
        let files = FILES
            .iter()
            .map(|f| {
                let p = dir.join(f.replace("{epoch}", &epoch));
                let bytes = std::fs::read(&p).expect("checkpoint file");
                (p, bytes)
            })
            .collect();
        (dir, files)
    })
}

fn load(dir: &Path) -> egnn::Result<()> {
    let Some(ck) = Checkpoint::latest(dir)? else { return Ok(()) };
    ck.config()?;
    ck.split()?;
    ck.state()?;
    ck.load_best(&device())?;
    egnn::adamw::AdamW::new(0.01, 1e-8).load(&ck.epoch_dir.join("optimizer.bin"))?;
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    init();
    let Some((&select, file)) = data.split_first() else { return };
    let (dir, files) = template();
    let (path, original) = &files[select as usize % files.len()];
    std::fs::write(path, file).expect("writing the fuzzed file");
    if let Err(e) = load(dir) {
        one_line(&e);
    }
    std::fs::write(path, original).expect("restoring the file");
});
