//! What one CbDF round costs an agent and its links: copy its PDF into a
//! message, encode it, decode two neighbours' messages, average three PDFs
//! (a ring), on 100 x 100 and 200 x 200 grids. Prints the bytes one round
//! puts on each link.
//!
//! `cargo bench -p agent --bench consensus -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use criterion::{criterion_group, BenchmarkId, Criterion};

use estimation::consensus::Cbdf;
use estimation::estimator::Estimator;
use estimation::filter::Grid;
use protocol::agent_to_agent::{AgentMessage, Payload};
use protocol::model::{EstimatorKind, FifoOptions, TargetModel};
use protocol::orchestrator_to_agent::{AgentSpec, ClockMode, TransportLimits};
use protocol::sensor::{SensorDomain, SensorModel, SensorSpec};
use protocol::{decode, encode, GridSpec, Header, SwarmId};

fn spec(side: u32) -> AgentSpec {
    AgentSpec {
        swarm: SwarmId(1),
        agent: 0,
        seed: 1,
        steps: 50,
        grid: GridSpec { x_min: 0.0, x_max: 100.0, y_min: 0.0, y_max: 100.0, nx: side, ny: side },
        sensors: vec![SensorSpec { model: SensorModel::Range { sigma: 5.0 }, domain: SensorDomain::default() }; 3],
        targets: vec![TargetModel::STATIC],
        estimators: vec![EstimatorKind::Cbdf],
        fifo: FifoOptions::default(),
        clock: ClockMode::Lockstep,
        first_step: 1,
        previous_last_step: 0,
        cbdf_rounds: 10,
        limits: TransportLimits { max_message_bytes: 1 << 26, subscriber_buffer: 14 },
        prior: protocol::planning::Prior::Uniform,
        mission: None,
        teamwork: None,
    }
}

fn round(c: &mut Criterion) {
    let mut group = c.benchmark_group("cbdf_round");
    for side in [100u32, 200] {
        let spec = spec(side);
        let Ok(grid) = Grid::new(spec.grid) else { return };
        let Ok(mut cbdf) = Cbdf::new(&spec, &grid) else { return };
        let header = Header { swarm: SwarmId(1), sender: 0, step: 1 };
        let payloads = |c: &Cbdf| c.share(1).into_iter().collect::<Vec<_>>();
        let neighbour = encode(&AgentMessage { header, payloads: payloads(&cbdf), people: vec![] });
        println!("cbdf {side}x{side}: {} bytes per round per link", neighbour.len());
        group.bench_with_input(BenchmarkId::from_parameter(format!("{side}x{side}")), &side, |b, _| {
            b.iter(|| {
                let mine = encode(&AgentMessage { header, payloads: payloads(&cbdf), people: vec![] });
                let got: Vec<AgentMessage> =
                    (0..2).filter_map(|_| decode::<AgentMessage>(black_box(&neighbour)).ok()).collect();
                let received: Vec<&Payload> = got.iter().filter_map(|m| m.payloads.first()).collect();
                let _ = cbdf.mix(1, &received);
                black_box(mine.len())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, round);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
