//! `corral mdp train --quick` writes a policy file that loads; `corral mdp show` prints its
//! header.

use std::process::Command;

fn corral(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_corral"))
        .args(args)
        .output()
        .expect("run corral");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn mdp_train_quick_writes_a_loadable_policy() {
    let dir = std::env::temp_dir().join(format!("corral-cli-mdp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("quick.policy");
    let f = file.to_str().unwrap();
    let (code, out, err) = corral(&["mdp", "train", "--quick", "--seed", "3", "--out", f]);
    assert_eq!(code, 0, "stdout:\n{out}\nstderr:\n{err}");
    assert!(out.contains("policy written to"), "{out}");
    assert!(out.contains("value iteration"), "{out}");
    let p = corral_mdp::Policy::load(&file).unwrap();
    assert_eq!(p.max_chain(), 1);
    assert_eq!(p.header().train.seed, 3);

    let (code, out, err) = corral(&["mdp", "show", f]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["format"], "corral-mdp policy");
    assert!(v["fitted"]["table_friction"].as_f64().unwrap() > 0.0);

    // a file that is not a policy: exit code 2 and a message naming the file
    let bad = dir.join("bad.policy");
    std::fs::write(&bad, b"hello, this is not a policy file at all").unwrap();
    let (code, _, err) = corral(&["mdp", "show", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("bad.policy") && err.contains("magic"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
