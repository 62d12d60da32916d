//! Every black-box test of the tests crate in one test binary: one link instead of one per
//! file. cargo-nextest still runs each test in a process of its own (`make test`), so tests
//! share nothing but the machine; `cargo test` runs them as threads of one process, which they
//! also allow (each starts its own server, browser and data folder).

mod calibration_support;

mod archive;
mod archive_postgres;
mod archive_tls;
mod browser_archive;
mod browser_calibration;
mod browser_coefficients;
mod browser_compare;
mod browser_history;
mod browser_live;
mod browser_live_page;
mod browser_shell;
mod browser_vector;
mod calibration_comparison;
mod calibration_crash;
mod calibration_idle_clients;
mod calibration_refusals;
mod calibration_session;
mod calibration_vector;
mod history;
mod i18n_catalogues;
mod link_coefficients;
mod link_conversion;
mod link_fanout;
mod link_faults;
mod link_recording;
mod link_reference;
mod link_stream;
mod serve;
mod setup_toolchain_check;
mod setup_tools;
