//! The cluster files in `deploy/` are well-formed and wired to the shard
//! option: the Kubernetes Job parses as YAML, is an Indexed Job whose
//! completions, parallelism and shard count agree, and maps
//! `JOB_COMPLETION_INDEX` to `--shard`; the Slurm scripts pass `bash -n` and
//! map `SLURM_ARRAY_TASK_ID` to `--shard`; every `smcplan` option they use
//! is one `smcplan validate --help` lists; the Dockerfile is a multi-stage
//! build whose sources exist.

mod common;

use common::run::smcplan;
use std::path::{Path, PathBuf};
use yaml_rust2::{Yaml, YamlLoader};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(repo(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// The `--long` options in `text`.
fn long_options(text: &str) -> Vec<String> {
    let mut found: Vec<String> = text
        .split(|c: char| c.is_whitespace() || c == '"' || c == '\'')
        .filter(|w| w.starts_with("--") && w.len() > 2)
        .map(|w| w.split('=').next().unwrap_or(w).to_string())
        .collect();
    found.sort();
    found.dedup();
    found
}

/// Every option of `validate` used in `text` exists.
fn assert_validate_accepts(what: &str, text: &str) {
    let help = smcplan(["validate", "--help"]);
    assert_eq!(help.code, Some(0), "{}", help.stderr);
    for option in long_options(text) {
        assert!(
            help.stdout.contains(&option),
            "{what} passes {option} to `smcplan validate`, which has no such option"
        );
    }
}

fn job(docs: &[Yaml]) -> &Yaml {
    docs.iter()
        .find(|d| d["kind"].as_str() == Some("Job"))
        .expect("a Job in campaign.yaml")
}

#[test]
fn kubernetes_job_is_indexed_and_wired_to_the_shard() {
    let text = read("deploy/kubernetes/campaign.yaml");
    let docs = YamlLoader::load_from_str(&text).expect("campaign.yaml is YAML");
    let job = job(&docs);
    assert_eq!(job["apiVersion"].as_str(), Some("batch/v1"));
    let spec = &job["spec"];
    assert_eq!(spec["completionMode"].as_str(), Some("Indexed"));
    let completions = spec["completions"].as_i64().expect("completions");
    assert_eq!(spec["parallelism"].as_i64(), Some(completions));
    let container = &spec["template"]["spec"]["containers"][0];
    let shards = container["env"]
        .as_vec()
        .expect("env")
        .iter()
        .find(|e| e["name"].as_str() == Some("SHARDS"))
        .and_then(|e| e["value"].as_str())
        .expect("a SHARDS variable");
    assert_eq!(
        shards.parse::<i64>(),
        Ok(completions),
        "SHARDS vs completions"
    );
    let args: Vec<&str> = container["args"]
        .as_vec()
        .expect("args")
        .iter()
        .filter_map(Yaml::as_str)
        .collect();
    let line = args.join(" ");
    assert!(line.contains("smcplan validate"), "{line}");
    assert!(
        line.contains("--shard \"$((JOB_COMPLETION_INDEX + 1))/$SHARDS\""),
        "{line}"
    );
    assert!(line.contains("$JOB_COMPLETION_INDEX.json"), "{line}");
    // The world is one the image ships (`COPY worlds /worlds`).
    let world = line
        .split_whitespace()
        .find(|w| w.starts_with("/worlds/"))
        .expect("a world under /worlds/");
    assert!(
        repo(&world[1..]).is_file(),
        "{world} is not a shipped world"
    );
    // The results volume is the claim the file defines.
    let claim = spec["template"]["spec"]["volumes"][0]["persistentVolumeClaim"]["claimName"]
        .as_str()
        .expect("a claim");
    assert!(docs
        .iter()
        .any(|d| d["kind"].as_str() == Some("PersistentVolumeClaim")
            && d["metadata"]["name"].as_str() == Some(claim)));
    assert_validate_accepts("campaign.yaml", &line);
}

#[test]
fn slurm_scripts_parse_and_map_the_array_to_the_shard() {
    for script in ["deploy/slurm/campaign.sbatch", "deploy/slurm/e2e.sh"] {
        let status = std::process::Command::new("bash")
            .arg("-n")
            .arg(repo(script))
            .status()
            .expect("bash runs");
        assert!(status.success(), "{script} does not parse");
    }
    let sbatch = read("deploy/slurm/campaign.sbatch");
    assert!(sbatch.contains("#SBATCH"), "no #SBATCH directives");
    assert!(
        sbatch.contains("shard=\"$((SLURM_ARRAY_TASK_ID + 1))/${SLURM_ARRAY_TASK_COUNT}\""),
        "the array index is not mapped to the shard"
    );
    assert!(sbatch.contains("--shard \"$shard\""));
    let command: String = sbatch
        .lines()
        .skip_while(|l| !l.starts_with("exec "))
        .collect::<Vec<_>>()
        .join(" ");
    assert_validate_accepts("campaign.sbatch", &command);
    let e2e = read("deploy/slurm/e2e.sh");
    for needed in [
        "sbatch --wait --array=0-",
        "merge",
        "cmp -s",
        "trap cleanup EXIT",
    ] {
        assert!(e2e.contains(needed), "e2e.sh lacks `{needed}`");
    }
}

#[test]
fn dockerfile_is_multi_stage_with_existing_sources() {
    let text = read("deploy/Dockerfile");
    let froms: Vec<&str> = text.lines().filter(|l| l.starts_with("FROM ")).collect();
    assert_eq!(froms.len(), 2, "{froms:?}");
    assert!(froms[0].contains(" AS build"), "{}", froms[0]);
    assert!(froms[1].contains("slim"), "{}", froms[1]);
    assert!(text.contains("COPY --from=build /src/target/release/smcplan"));
    for line in text
        .lines()
        .filter(|l| l.starts_with("COPY ") && !l.contains("--from"))
    {
        let parts: Vec<&str> = line.split_whitespace().collect();
        for source in &parts[1..parts.len() - 1] {
            assert!(repo(source).exists(), "Dockerfile copies missing {source}");
        }
    }
    assert!(text.contains("--bin smcplan"));
}
