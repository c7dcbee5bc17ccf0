//! Integration tests: the real server on an ephemeral port with a temporary database.

mod access;
mod cli;
mod command;
mod contract;
mod crash;
mod data;
mod errors;
mod extend;
mod external;
mod fixture;
mod helpers;
mod nats;
mod openapi;
mod statuses;
mod study;
mod ui;
