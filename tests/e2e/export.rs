//! `swarm export RUN_DIR --mcap FILE` (issue 17): the file read back with
//! the `mcap` crate's reader has every schema and channel, one pose per
//! robot per step (steps x agents), and each posterior grid equal, bit for
//! bit, to the `.npy` it came from.

use std::collections::{BTreeMap, BTreeSet};

use crate::common::*;

#[test]
fn mcap_export_reads_back_whole() {
    let out = out_dir("export-mcap");
    let cfg = crate::tools::tools_config();
    let status = swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let file = out.with_extension("mcap");
    let export = swarm(&["export", out.to_str().unwrap(), "--mcap", file.to_str().unwrap()]).output().unwrap();
    assert!(export.status.success(), "{}", String::from_utf8_lossy(&export.stderr));

    let bytes = std::fs::read(&file).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    let schemas: BTreeSet<String> = summary.schemas.values().map(|s| s.name.clone()).collect();
    for name in ["foxglove.Grid", "foxglove.PoseInFrame", "foxglove.FrameTransform", "foxglove.SceneUpdate", "foxglove.Log", "swarm.Estimates"] {
        assert!(schemas.contains(name), "no schema {name}: {schemas:?}");
    }
    for s in summary.schemas.values() {
        assert_eq!(s.encoding, "jsonschema");
        let schema: serde_json::Value = serde_json::from_slice(&s.data).unwrap();
        assert_eq!(schema["title"], s.name.as_str());
    }

    let run = json(&out.join("run.json"));
    let steps = run["steps"].as_u64().unwrap();
    let agents = run["agents"].as_array().unwrap().len() as u64;
    let pdfs: Vec<(String, i64, u16, u32)> = RecordDir::new(&out)
        .pdfs()
        .unwrap()
        .into_iter()
        .flat_map(|((est, agent, step), files)| files.into_keys().map(move |t| (est.clone(), agent, t, step)).collect::<Vec<_>>())
        .collect();
    assert!(pdfs.len() >= 3 * 2 * 3, "{pdfs:?}");

    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut by_schema: BTreeMap<String, u64> = BTreeMap::new();
    let mut grids_checked = 0;
    let (nx, ny) = (run["grid"]["nx"].as_u64().unwrap() as usize, run["grid"]["ny"].as_u64().unwrap() as usize);
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let m = message.unwrap();
        assert_eq!(m.channel.message_encoding, "json");
        let schema = m.channel.schema.as_ref().expect("every channel has a schema").name.clone();
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
        *by_schema.entry(schema.clone()).or_default() += 1;
        let body: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let step = m.log_time / 1_000_000_000;
        assert_eq!(m.log_time % 1_000_000_000, 0);
        match schema.as_str() {
            "foxglove.SceneUpdate" => {
                for e in body["entities"].as_array().unwrap() {
                    assert_eq!(e["timestamp"]["sec"], step, "{}", m.channel.topic);
                    assert_eq!(e["frame_id"], "world");
                }
            }
            _ => assert_eq!(body["timestamp"]["sec"], step, "{}", m.channel.topic),
        }
        if schema == "foxglove.Grid" {
            // /robot/<i>/posterior/<estimator>/t<t> or /cf/posterior/t<t>
            let parts: Vec<&str> = m.channel.topic.trim_start_matches('/').split('/').collect();
            let (est, agent, target) = match parts.as_slice() {
                ["robot", i, "posterior", est, t] => (est.to_string(), i.parse::<i64>().unwrap(), &t[1..]),
                ["cf", "posterior", t] => ("cf".to_owned(), -1, &t[1..]),
                other => panic!("grid on {other:?}"),
            };
            let npy_path = out.join("pdf").join(&est).join(format!("a{agent}_t{target}_k{step}.npy"));
            let (shape, want) = npy(&npy_path);
            assert_eq!(shape, [ny, nx]);
            assert_eq!(body["column_count"], nx);
            assert_eq!(body["row_stride"], nx * 8);
            assert_eq!(body["fields"][0]["type"], 8, "FLOAT64");
            assert_eq!(body["cell_size"]["x"], 1.0);
            assert_eq!(body["pose"]["position"]["x"], run["grid"]["x_min"]);
            let data = orchestrator::export::foxglove::unbase64(body["data"].as_str().unwrap()).unwrap();
            let got: Vec<f64> = data.chunks(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
            assert_eq!(got.len(), want.len());
            assert!(got.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()), "{npy_path:?} differs");
            grids_checked += 1;
        }
    }
    assert_eq!(grids_checked, pdfs.len(), "one grid per recorded PDF");
    for i in 0..agents {
        for kind in ["pose", "tf", "estimates"] {
            assert_eq!(counts.get(&format!("/robot/{i}/{kind}")), Some(&steps), "/robot/{i}/{kind}");
        }
    }
    assert_eq!(by_schema["foxglove.PoseInFrame"], steps * agents + steps, "robots and the target");
    assert_eq!(by_schema["foxglove.FrameTransform"], steps * agents);
    assert_eq!(counts["/target/0/pose"], steps);
    assert_eq!(counts["/links"], steps);
    assert_eq!(counts["/events"], events(&out).len() as u64);
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, counts.values().sum::<u64>());
    assert_eq!(summary.channels.len(), counts.len(), "no channel without messages");
}
