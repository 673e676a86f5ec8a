//! `onboard inspect` and `onboard verify-model`: a model file checked on the
//! device itself against the contract and its golden vectors (the
//! tolerance rule is the golden files': `onboard::boat::golden`).

use std::path::{Path, PathBuf};

use onboard::boat::golden::{CLOSE_ABS, CLOSE_REL, Golden, GoldenError, Verdict, compare};
use onboard::boat::model::{ModelError, TractPolicy};
use onboard::no_heap::policy::Policy;

/// Why `inspect` or `verify-model` could not do their work (a model that
/// fails verification is not an error: it is the verdict).
#[derive(Debug, thiserror::Error)]
pub enum ModelCmdError {
    /// The model file: unreadable, or not of the contract.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The golden file.
    #[error("{}: {source}", path.display())]
    Golden { path: PathBuf, source: GoldenError },
    /// A file to write.
    #[error("{}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A runtime this build does not have.
    #[error(
        "--runtime {0}: this onboard was built without ONNX Runtime (the `ort` feature); check with --runtime tract, or build with --features ort"
    )]
    NoRuntime(&'static str),
    /// A runtime failed on a golden input.
    #[error("{runtime}: {message}")]
    Inference {
        runtime: &'static str,
        message: String,
    },
}

pub fn inspect(path: &Path) -> Result<(), ModelCmdError> {
    let policy = TractPolicy::load(path, None)?;
    let info = policy.info();
    println!("model      {}", info.path.display());
    println!("sha256     {}", info.sha256);
    println!(
        "input      state f32 [batch, {}]",
        join(&info.input_shape())
    );
    println!("output     q f32 [batch, {}, 8]", info.agents);
    for (k, v) in &info.props {
        println!("{k:<22} {v}");
    }
    Ok(())
}

fn join(v: &[usize]) -> String {
    v.iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The golden inputs with this runtime's outputs in place of the
/// reference's: a golden file another machine can be checked against (the
/// aarch64 build against the x86_64 one).
fn write_outputs(
    golden: &Golden,
    policy: &mut TractPolicy,
    to: &Path,
) -> Result<(), ModelCmdError> {
    let agents = policy.agents();
    let mut q = vec![[0.0f32; 8]; agents];
    let mut mine = golden.clone();
    let n_in = golden.input_len();
    for (k, out) in mine.outputs.chunks_exact_mut(agents * 8).enumerate() {
        policy
            .q_values(&golden.inputs[k * n_in..(k + 1) * n_in], &mut q)
            .map_err(|e| ModelCmdError::Inference {
                runtime: "tract",
                message: e.to_string(),
            })?;
        out.copy_from_slice(q.as_flattened());
    }
    mine.header.producer = format!(
        "onboard {} tract {}",
        env!("CARGO_PKG_VERSION"),
        std::env::consts::ARCH
    );
    std::fs::write(to, mine.to_bytes()).map_err(|source| ModelCmdError::Write {
        path: to.to_path_buf(),
        source,
    })
}

/// Which runtimes `verify-model` checks.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Runtime {
    /// tract, the boat's runtime.
    Tract,
    /// ONNX Runtime (the `ort` feature; the library from ORT_DYLIB_PATH).
    Ort,
    /// Both (refused by a build without `ort`).
    All,
}

pub fn verify(
    path: &Path,
    golden_path: Option<PathBuf>,
    runtime: Runtime,
    write_golden: Option<PathBuf>,
) -> Result<bool, ModelCmdError> {
    let golden_path = golden_path.unwrap_or_else(|| path.with_extension("golden"));
    let golden = Golden::read(&golden_path).map_err(|source| ModelCmdError::Golden {
        path: golden_path.clone(),
        source,
    })?;
    let mut policy = TractPolicy::load(path, None)?;
    let info = policy.info().clone();
    if golden.header.model_sha256 != info.sha256 {
        println!(
            "golden file {} was made for another model (sha256 {}), not {} (sha256 {}): FAIL",
            golden_path.display(),
            golden.header.model_sha256,
            path.display(),
            info.sha256
        );
        return Ok(false);
    }
    if golden.header.input_shape != info.input_shape()
        || golden.header.output_shape != vec![info.agents, 8]
    {
        println!(
            "golden shapes {:?} → {:?} do not fit the model ({:?} → [{}, 8]): FAIL",
            golden.header.input_shape,
            golden.header.output_shape,
            info.input_shape(),
            info.agents
        );
        return Ok(false);
    }
    let runtimes: Vec<&str> = match runtime {
        Runtime::Tract => vec!["tract"],
        Runtime::Ort if cfg!(feature = "ort") => vec!["ort"],
        Runtime::All if cfg!(feature = "ort") => vec!["tract", "ort"],
        Runtime::Ort | Runtime::All => {
            return Err(ModelCmdError::NoRuntime(if runtime == Runtime::Ort {
                "ort"
            } else {
                "all"
            }));
        }
    };
    if let Some(to) = write_golden {
        write_outputs(&golden, &mut policy, &to)?;
        println!("tract outputs written to {}", to.display());
    }
    let mut all = true;
    for name in runtimes {
        let v = match name {
            "tract" => compare(&golden, info.agents, |obs, q| {
                policy.q_values(obs, q).map_err(|e| e.to_string())
            })
            .map_err(|message| ModelCmdError::Inference {
                runtime: "tract",
                message,
            })?,
            _ => ort_verdict(path, &info, &golden)?,
        };
        let pass = v.pass();
        all &= pass;
        println!(
            "{name}: {} samples, max abs err {:.2e}, max rel err {:.2e} (tolerance {CLOSE_ABS:.0e} + {CLOSE_REL:.0e}·|q|: worst {:.2} of it), greedy actions identical {}/{} ({} within tolerance of a tie): {}",
            v.samples,
            v.max_abs,
            v.max_rel,
            v.worst,
            v.identical,
            v.actions,
            v.ambiguous,
            if pass { "PASS" } else { "FAIL" }
        );
    }
    Ok(all)
}

#[cfg(feature = "ort")]
fn ort_verdict(
    path: &Path,
    info: &onboard::boat::model::ModelInfo,
    golden: &Golden,
) -> Result<Verdict, ModelCmdError> {
    let mut ort = onboard::boat::ort_runtime::OrtPolicy::load(path, info)?;
    compare(golden, info.agents, |obs, q| {
        ort.q_values(obs, q).map_err(|e| e.to_string())
    })
    .map_err(|message| ModelCmdError::Inference {
        runtime: "ort",
        message,
    })
}

#[cfg(not(feature = "ort"))]
fn ort_verdict(
    _path: &Path,
    _info: &onboard::boat::model::ModelInfo,
    _golden: &Golden,
) -> Result<Verdict, ModelCmdError> {
    Err(ModelCmdError::NoRuntime("ort"))
}
