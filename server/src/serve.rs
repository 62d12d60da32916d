//! `taratura serve`: opens the database, the instrument link (a serial port or the built-in
//! simulator), the reference magnetometer and the recorder, and serves HTTP until Ctrl-C.

use std::sync::Arc;

use anyhow::Context;
use axum::serve::ListenerExt;
use tokio::signal::unix::{SignalKind, signal};
use tracing_subscriber::EnvFilter;

use crate::auth::{
    CurrentUser, Operator, ensure_first_operator, first_operator_notice, spawn_control_watch,
};
use crate::cli::serve::ServeArgs;
use crate::instrument::{SerialConfig, spawn_serial};
use crate::recording::{LemiBinRecorder, RecordableFrame, spawn_recorder};
use crate::reference::{
    ReferenceJournal, ReferenceSerialConfig, ReferenceStore, spawn_reference_serial,
};
use crate::simulator::{self, SimConfig, SimulatorHandle, Truth, control_router};
use crate::storage::connect::DatabaseUrl;
use crate::storage::{DATABASE_FILE, HistoryStore, Storage};
use crate::{AppState, bridge};

/// The simulator's saved world, in `<data-dir>/simulator/`.
pub const SIMULATOR_STATE_FILE: &str = "state.json";

/// Structured logs on stderr; `RUST_LOG` overrides the default level.
pub fn init_logging() {
    let filter = EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| EnvFilter::new("info,tower_http=info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

pub async fn serve(args: ServeArgs) -> anyhow::Result<()> {
    // Read before anything else starts: a wrong file is an error at once, not a server that
    // comes up without https.
    let tls = match (&args.tls_cert, &args.tls_key) {
        (Some(cert), Some(key)) => Some(crate::tls::server_config(cert, key)?),
        _ => None,
    };
    if args.archive && tls.is_none() && !args.listen.ip().is_loopback() {
        anyhow::bail!(
            "--archive on {} needs --tls-cert and --tls-key: the archive answers only over TLS \
             or on a loopback address (its tokens and the observatories' records would \
             otherwise cross the network in clear)",
            args.listen
        );
    }
    raise_open_file_limit();
    let storage = open_storage(&args).await?;
    let mut state = AppState::build(args.ui_dir.clone(), storage);
    state.allowed_origins = args.allowed_origins.clone();
    state.https = tls.is_some();
    if let (Some(url), Some(token_file)) = (&args.archive_url, &args.archive_token_file) {
        let link = crate::archive::ArchiveLink::new(url, token_file, args.archive_ca.as_deref())?;
        tracing::info!(archive = %link.url, "pushing the history to the archive");
        state.archive = Some(link);
    }

    let mut router_extra = None;
    // Kept alive for as long as the server runs: dropping it stops the simulation.
    let mut sim_handle = None;
    let mut reference = ReferenceStore::default();
    let (lemi_port, reference_port) = if args.simulate {
        let sim = start_simulator(&args).await?;
        let lemi = sim.lemi_pty_path().display().to_string();
        let gsm = sim.gsm_pty_path().display().to_string();
        println!("simulated lemi025 on {lemi}");
        println!("simulated gsm90 on {gsm}");
        router_extra = Some(control_router(sim.control()));
        // The simulated instruments live on the simulation's clock, which at a rate above 1
        // runs ahead of the wall clock: judge their readings' "future" by it.
        let clock = sim.clock();
        reference = reference.with_clock(Arc::new(move || simulator::clock::utc_of(clock.now_s())));
        sim_handle = Some(sim);
        (Some(lemi), Some(gsm))
    } else {
        (args.port.clone(), args.reference_port.clone())
    };

    let journal_dir = args.data_dir.join("reference");
    let journal = ReferenceJournal::open(&journal_dir).with_context(|| {
        format!(
            "cannot keep the reference readings in {}",
            journal_dir.display()
        )
    })?;
    let (reference, restored) = reference.with_journal(journal).with_context(|| {
        format!(
            "reading the reference readings in {}",
            journal_dir.display()
        )
    })?;
    for line in &restored.skipped {
        tracing::warn!(%line, "a reference journal line was not a reading (cut by a crash?)");
    }
    if !restored.readings.is_empty() {
        tracing::info!(
            readings = restored.readings.len(),
            "reference readings restored from the journal"
        );
    }
    state.reference = Arc::new(reference);

    if let Some(port) = &lemi_port {
        let mut config = SerialConfig::new(port.clone());
        config.baud = args.baud;
        let instrument = spawn_serial(config);
        tracing::info!(port = %port, baud = args.baud, "LEMI-025 link started");
        if !args.no_record {
            let dir = args.data_dir.join("recordings");
            let recorder = LemiBinRecorder::new(&dir, &args.sensor_id)
                .with_context(|| format!("cannot record into {}", dir.display()))?;
            let (_task, health) = spawn_recorder(instrument.frames(), recorder);
            state.recording = Some(health);
            state.recordings_dir = Some(dir.clone());
            tracing::info!(dir = %dir.display(), "recording the raw stream as LemiBin");
        }
        state.instrument = Some(instrument);
    } else {
        tracing::warn!("no instrument: start with --port PATH or --simulate");
    }
    if let Some(port) = &reference_port {
        let mut config = ReferenceSerialConfig::new(port.clone());
        config.baud_rate = args.reference_baud;
        config.instrument = args.reference_model;
        spawn_reference_serial(config, state.reference.clone());
        tracing::info!(port = %port, "reference magnetometer link started");
    }

    let observatory = own_observatory(&args, state.storage.as_ref()).await?;
    state.history = crate::history::History::new(observatory);

    let state = Arc::new(state);
    if state.instrument.is_some() {
        tokio::spawn(read_coefficients_when_streaming(state.clone()));
    }
    bridge::spawn(state.clone());
    if state.instrument.is_some() {
        let resumed = crate::calibration::resume::resume_all(&state)
            .await
            .context("reading the active calibration sessions")?;
        if resumed > 0 {
            tracing::info!(resumed, "active calibration sessions resumed");
        }
    }
    spawn_control_watch(state.clone());
    crate::archive::outbox::spawn(state.clone());
    let mut router = crate::app::routes(state.clone());
    if args.archive {
        tracing::info!("this server is an archive: observatories push at /api/archive/items");
        router = router.nest(
            "/api",
            crate::archive::ingest::router().with_state(state.clone()),
        );
    }
    if let Some(extra) = router_extra {
        // Looking at the simulation needs a login; moving the virtual sensor is the operator's.
        let guarded = extra.layer(axum::middleware::from_fn_with_state(
            state.clone(),
            simulator_access,
        ));
        router = router.nest("/api/simulator", guarded);
    }
    let router = crate::app::with_guards(router, state);

    let listener = tokio::net::TcpListener::bind(args.listen)
        .await
        .with_context(|| format!("cannot listen on {}", args.listen))?;
    let local = listener.local_addr().context("reading the bound address")?;
    tracing::info!(version = env!("CARGO_PKG_VERSION"), %local, https = tls.is_some(), "taratura listening");
    // Registered before the banner: a service manager's SIGTERM right after start must stop
    // the server as cleanly as a Ctrl-C (new connections refused, requests in progress
    // answered), not kill it. Recording needs no more: each record is written and flushed
    // whole.
    let mut interrupt = signal(SignalKind::interrupt()).context("installing the Ctrl-C handler")?;
    let mut terminate =
        signal(SignalKind::terminate()).context("installing the SIGTERM handler")?;
    let shutdown = async move {
        tokio::select! {
            _ = interrupt.recv() => {}
            _ = terminate.recv() => {}
        }
        tracing::info!("shutting down");
    };
    let served = match tls {
        Some(config) => {
            let listener = crate::tls::TlsListener::new(listener, config)
                .context("reading the bound address")?;
            // One line on stdout that scripts and tests can wait for.
            println!("taratura listening on https://{local}");
            axum::serve(listener, router)
                .with_graceful_shutdown(shutdown)
                .await
        }
        None => {
            // Live messages are small writes: without TCP_NODELAY, Nagle's algorithm holds one
            // back until the browser's delayed ACK (40 ms on Linux) — the tail the latency
            // bench showed.
            let listener = listener.tap_io(|tcp| {
                if let Err(error) = tcp.set_nodelay(true) {
                    tracing::debug!(%error, "cannot set TCP_NODELAY on a connection");
                }
            });
            println!("taratura listening on http://{local}");
            axum::serve(listener, router)
                .with_graceful_shutdown(shutdown)
                .await
        }
    }
    .context("HTTP server failed");
    // Waited for, not just dropped: its last save records the exact time it stopped.
    if let Some(sim) = sim_handle.take() {
        sim.shutdown().await;
    }
    served
}

/// Every connection holds a file descriptor, idle or slow ones too: with the soft limit of many
/// systems (1 024) a thousand idle browsers would leave none for the recording's next day file
/// or the database. The soft limit is raised to the hard one, which needs no privilege.
fn raise_open_file_limit() {
    use nix::sys::resource::{Resource, getrlimit, setrlimit};
    match getrlimit(Resource::RLIMIT_NOFILE) {
        Ok((soft, hard)) if soft < hard => match setrlimit(Resource::RLIMIT_NOFILE, hard, hard) {
            Ok(()) => tracing::debug!(from = soft, to = hard, "open-file limit raised"),
            Err(err) => {
                tracing::warn!(soft, hard, error = %err, "cannot raise the open-file limit")
            }
        },
        Ok(_) => {}
        Err(err) => tracing::warn!(error = %err, "cannot read the open-file limit"),
    }
}

async fn simulator_access(
    axum::extract::State(state): axum::extract::State<Arc<AppState>>,
    request: axum::extract::Request,
    next: axum::middleware::Next,
) -> axum::response::Response {
    use axum::extract::FromRequestParts;
    use axum::response::IntoResponse;
    let (mut parts, body) = request.into_parts();
    let allowed = if parts.method == axum::http::Method::GET {
        CurrentUser::from_request_parts(&mut parts, &state)
            .await
            .map(|_| ())
    } else {
        Operator::from_request_parts(&mut parts, &state)
            .await
            .map(|_| ())
    };
    match allowed {
        Ok(()) => {
            next.run(axum::extract::Request::from_parts(parts, body))
                .await
        }
        Err(refused) => refused.into_response(),
    }
}

/// The built-in simulator on ptys, its links in `<data-dir>/simulator/`, its world saved in
/// `<data-dir>/simulator/state.json`: a restarted server finds the instrument as it left it.
async fn start_simulator(args: &ServeArgs) -> anyhow::Result<SimulatorHandle> {
    let truth = match &args.sim_truth {
        Some(path) => Truth::load(path)?,
        None => Truth::default(),
    };
    let link_dir = args.data_dir.join("simulator");
    std::fs::create_dir_all(&link_dir)
        .with_context(|| format!("cannot create {}", link_dir.display()))?;
    let config = SimConfig {
        truth,
        seed: args.sim_seed.unwrap_or(1),
        rate_hz: args.sim_rate,
        state_file: Some(link_dir.join(SIMULATOR_STATE_FILE)),
        link_dir,
        start_time: None,
    };
    simulator::start(config)
        .await
        .context("starting the simulator")
}

impl RecordableFrame for crate::instrument::ReceivedFrame {
    fn raw(&self) -> &[u8; 153] {
        &self.raw
    }
    fn received_at(&self) -> chrono::DateTime<chrono::Utc> {
        self.received_at
    }
}

/// Once the instrument streams, read its coefficients so that K1 (for the one-step null) and
/// the stored set are known and shown; as the vendor software does on connecting.
async fn read_coefficients_when_streaming(state: Arc<AppState>) {
    let Some(instrument) = state.instrument.clone() else {
        return;
    };
    let mut status = instrument.status_changes();
    loop {
        if status.borrow_and_update().recording {
            break;
        }
        if status.changed().await.is_err() {
            return;
        }
    }
    // The serial number first (its own stop of acquisition): both reads are over before the
    // coefficients are shown, so a client that waits for them sees no gap after.
    crate::history::serial_number(&state, &instrument).await;
    match crate::commands::read_coefficients(&instrument).await {
        Ok(coefficients) => {
            tracing::info!("instrument coefficients read");
            crate::history::record_set(
                &state,
                &instrument,
                &coefficients,
                crate::history::SetOrigin::read(),
                crate::history::SERVER_USER,
            )
            .await;
        }
        Err(err) => tracing::warn!(error = %err, "could not read the instrument's coefficients"),
    }
}

/// The observatory given on the command line (then stored as this server's), else the one
/// stored by an earlier start or set in the page.
async fn own_observatory(
    args: &ServeArgs,
    storage: &dyn HistoryStore,
) -> anyhow::Result<Option<taratura_shared::api::Observatory>> {
    let Some(code) = &args.observatory else {
        return Ok(storage.own_observatory().await?);
    };
    let observatory = taratura_shared::api::Observatory {
        code: code.clone(),
        name: args
            .observatory_name
            .clone()
            .unwrap_or_else(|| code.clone()),
        latitude: args.observatory_latitude,
        longitude: args.observatory_longitude,
        elevation_m: args.observatory_elevation,
    };
    storage
        .set_own_observatory(&observatory)
        .await
        .context("storing the observatory")?;
    tracing::info!(observatory = %observatory.code, "observatory");
    Ok(Some(observatory))
}

/// The database `--database` names, else `<data_dir>/taratura.sqlite`; on first start prints
/// the generated operator password once on stdout.
async fn open_storage(args: &ServeArgs) -> anyhow::Result<Arc<dyn Storage>> {
    let url = args
        .database
        .clone()
        .unwrap_or_else(|| DatabaseUrl::Sqlite(args.data_dir.join(DATABASE_FILE)));
    let storage = crate::storage::connect::open(&url).await?;
    tracing::info!(database = ?url, "storage open");
    if let Some((name, password)) = ensure_first_operator(storage.as_ref()).await? {
        println!("{}", first_operator_notice(&name, &password));
    }
    Ok(storage)
}
