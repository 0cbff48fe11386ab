//! The Slurm job files of [`emit_slurm`]: `data.sbatch` (the data tables), `array.sbatch`
//! (`#SBATCH --array=0-(R-1)`, task K runs manifest row K), `aggregate.sbatch`, and
//! `submit.sh` chaining them with `--dependency=afterok:<data>` and
//! `--dependency=afterany:<array>` (the aggregation runs even when tasks fail, and lists
//! them). The jobs call the flag forms of `xtask ablation` (`--prepare --manifest F`,
//! `--run-row K --manifest F`, `--aggregate DIR`).

use std::path::Path;

use anyhow::{Context, Result, ensure};
use shared::Scene;
use shared::scene::RunSpec;

use super::{MANIFEST, write_plan};

/// The Slurm files of [`emit_slurm`]: (file name, text).
pub fn slurm_files(dir: &Path, runs: usize, bin: &Path) -> Vec<(&'static str, String)> {
    let dir = dir.display();
    let bin = bin.display();
    let common = format!(
        "#SBATCH --output={dir}/logs/%x-%A_%a.out\n\
         #SBATCH --cpus-per-task=2\n\
         set -euo pipefail\n\
         export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-2}}\"\n\
         BIN=\"${{ACTIVEFORCE_XTASK:-{bin}}}\"\n"
    );
    let data = format!(
        "#!/bin/bash\n#SBATCH --job-name=ablation-data\n{common}\
         exec \"$BIN\" ablation --prepare --manifest {dir}/{MANIFEST}\n"
    );
    let array = format!(
        "#!/bin/bash\n#SBATCH --job-name=ablation-run\n#SBATCH --array=0-{last}\n{common}\
         exec \"$BIN\" ablation --run-row \"$SLURM_ARRAY_TASK_ID\" --manifest {dir}/{MANIFEST}\n",
        last = runs - 1
    );
    let aggregate = format!(
        "#!/bin/bash\n#SBATCH --job-name=ablation-aggregate\n{common}\
         exec \"$BIN\" ablation --aggregate {dir}\n"
    );
    let submit = format!(
        "#!/bin/bash\n\
         # Submits the data job, the {runs}-task array after it, and the aggregation after the array\n\
         # (afterany: it runs even when some tasks fail, and lists them). Arguments go to every\n\
         # sbatch call, e.g. ./submit.sh --partition=cpu --account=myproject --time=02:00:00\n\
         set -euo pipefail\n\
         cd {dir}\n\
         data=$(sbatch --parsable \"$@\" data.sbatch); data=${{data%%;*}}\n\
         array=$(sbatch --parsable \"$@\" --dependency=afterok:$data array.sbatch); array=${{array%%;*}}\n\
         aggregate=$(sbatch --parsable \"$@\" --dependency=afterany:$array aggregate.sbatch); aggregate=${{aggregate%%;*}}\n\
         echo \"data job $data, array job $array ({runs} tasks), aggregation job $aggregate\"\n"
    );
    vec![("data.sbatch", data), ("array.sbatch", array), ("aggregate.sbatch", aggregate), ("submit.sh", submit)]
}

/// Writes the manifest, the scene and the Slurm scripts into `dir`, which becomes the
/// output folder of the jobs. `bin` is the xtask binary the jobs run.
pub fn emit_slurm(dir: &Path, scene: &Scene, runs: &[RunSpec], bin: &Path) -> Result<()> {
    ensure!(!runs.is_empty(), "the manifest has no runs");
    write_plan(dir, scene, runs)?;
    std::fs::create_dir_all(dir.join("logs")).with_context(|| format!("creating {}/logs", dir.display()))?;
    let dir = std::fs::canonicalize(dir).with_context(|| format!("resolving {}", dir.display()))?;
    for (name, text) in slurm_files(&dir, runs.len(), bin) {
        let path = dir.join(name);
        shared::io::write_atomic(&path, text.as_bytes())?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))
                .with_context(|| format!("making {} executable", path.display()))?;
        }
    }
    Ok(())
}
