//! End-to-end tests: the real `swarm` and `agent` binaries, real processes,
//! real shared memory. Each test writes its record under its own folder.

mod common;

mod author;
mod bad_input;
mod broken;
mod comparison;
mod control;
mod control_socket;
mod determinism;
mod disk;
mod export;
mod faults;
mod faults_exact;
mod fifo;
mod leftovers;
mod lifo_product;
mod live;
mod live_people;
mod planning;
mod likelihood;
mod memory;
mod people;
mod people_team;
mod record;
mod record_folder;
mod restart;
mod report;
mod scale;
mod scheduled;
mod signals;
mod tasks;
mod tasks_web;
mod tools;
mod trials;
mod trials_jobs;
mod two_hosts;
mod zenoh;
