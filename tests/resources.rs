//! The bounded paths run to their limits: input size (model, `#include`, evidence, capture),
//! image size and chain counts each stop with a message that names the limit, and the child's
//! peak memory (its maximum resident set, from `wait4`) stays far below what the unbounded
//! path took (the machine's memory for `/dev/zero`, 10.8 GB for a 30000x30000 PNG).

// A test binary of its own, not a module of tests/mlnc: a child's peak RSS (`ru_maxrss`) counts
// the memory of the process that spawned it (posix_spawn shares its address space until exec),
// so the parent must stay small while it measures.
#[path = "mlnc/common.rs"]
mod common;

use common::TempDir;
use std::process::{Command, Stdio};

/// What one run of `mlnc` did: exit code, standard error, peak resident memory in MiB.
struct Measured {
    code: i32,
    stderr: String,
    peak_mib: u64,
}

/// Runs `mlnc ARGS` with `env` set and measures its peak memory from its own rusage.
// The child is reaped by `wait4`, which clippy does not see.
#[allow(clippy::zombie_processes)]
fn measure(args: &[&str], env: &[(&str, &str)]) -> Measured {
    let mut child = Command::new(env!("CARGO_BIN_EXE_mlnc"))
        .args(args)
        .envs(env.iter().copied())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut stderr = String::new();
        std::io::Read::read_to_string(&mut pipe, &mut stderr).unwrap();
        stderr
    });
    let mut status = 0;
    // SAFETY: a zeroed rusage is a valid value, and `wait4` reaps our own child by its pid.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = child.id() as libc::pid_t;
    // A generous bound on each run, to catch a path that went quadratic (not a timing test:
    // every run here takes a second or two).
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    loop {
        let got = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if got == pid {
            break;
        }
        assert_eq!(got, 0, "wait4");
        if std::time::Instant::now() > deadline {
            child.kill().unwrap();
            panic!("mlnc {args:?} still running after 60 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let stderr = reader.join().unwrap();
    Measured {
        code: if libc::WIFEXITED(status) {
            libc::WEXITSTATUS(status)
        } else {
            -1
        },
        stderr,
        // ru_maxrss is in KiB on Linux.
        peak_mib: usage.ru_maxrss as u64 / 1024,
    }
}

fn refused(m: &Measured, text: &str, max_mib: u64, what: &str) {
    assert!(m.code == 1 || m.code == 2, "{what}: {}", m.stderr);
    assert!(
        m.stderr.contains(text),
        "{what}: expected `{text}` in\n{}",
        m.stderr
    );
    eprintln!("{what}: peak {} MiB", m.peak_mib);
    assert!(
        m.peak_mib < max_mib,
        "{what}: peak {} MiB, bound {max_mib} MiB",
        m.peak_mib
    );
}

#[test]
fn bounded_paths_stop_at_their_limits_in_little_memory() {
    let dir = TempDir::new("resources");
    let model = dir.write("m.mln", "t = {A, B}\nP(t)\n1.0 P(x)\n");
    let model = model.to_str().unwrap();
    let include = dir.write("inc.mln", "#include \"/dev/zero\"\n");
    let include = include.to_str().unwrap();
    let limit = [("MLNC_MAX_INPUT_BYTES", "16777216")];
    let at_16 = "larger than the input limit of 16777216 bytes (16.0 MiB); raise it with MLNC_MAX_INPUT_BYTES=";

    // Text inputs that never end, at a lowered limit: a few times the limit at most.
    let m = measure(&["check", "/dev/zero"], &limit);
    refused(&m, &format!("/dev/zero: cannot read: {at_16}"), 80, "model");
    let m = measure(&["check", include], &limit);
    refused(
        &m,
        &format!("cannot read `/dev/zero`: {at_16}"),
        80,
        "#include",
    );
    let m = measure(
        &["infer", "-i", model, "-e", "/dev/zero", "-q", "P"],
        &limit,
    );
    refused(&m, at_16, 80, "evidence");
    let m = measure(&["perceive", "/dev/zero"], &limit);
    refused(
        &m,
        "larger than the capture limit of 16777216 bytes",
        80,
        "capture",
    );

    // At the default limit (256 MiB): refused well under a GiB, not at the machine's memory.
    let m = measure(&["check", "/dev/zero"], &[]);
    refused(
        &m,
        "input limit of 268435456 bytes (256.0 MiB)",
        1024,
        "default limit",
    );

    // A regular file over the limit is refused from its size, before any of it is read.
    let sparse = dir.path("huge.db");
    std::fs::File::create(&sparse)
        .unwrap()
        .set_len(64 << 30)
        .unwrap();
    let m = measure(
        &[
            "infer",
            "-i",
            model,
            "-e",
            sparse.to_str().unwrap(),
            "-q",
            "P",
        ],
        &[],
    );
    refused(&m, "larger than the input limit", 40, "sparse 64 GiB file");

    // A PNG that claims 30000x30000 16-bit pixels (10.8 GB to decode): refused from its header.
    let png = dir.write("big.png", big_png_header(30000, 30000));
    let m = measure(&["perceive", png.to_str().unwrap()], &[]);
    refused(&m, "the image is 30000x30000 pixels", 40, "image size");

    // Chains: a million refused at once; the bound itself runs in bounded memory.
    let m = measure(
        &["infer", "-i", model, "-q", "P", "-numChains", "1000000"],
        &[],
    );
    refused(
        &m,
        "1000000 chains is more than 1024",
        40,
        "a million chains",
    );
    let m = measure(
        &[
            "infer",
            "-i",
            model,
            "-q",
            "P",
            "-numChains",
            "1024",
            "-maxSteps",
            "5",
            "-burnMinSteps",
            "0",
        ],
        &[],
    );
    assert_eq!(m.code, 0, "{}", m.stderr);
    eprintln!("1024 chains: peak {} MiB", m.peak_mib);
    assert!(m.peak_mib < 256, "1024 chains: peak {} MiB", m.peak_mib);
}

/// A PNG whose IHDR claims `w x h` 16-bit grey pixels, with a token IDAT.
fn big_png_header(w: u32, h: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = 0xFFFF_FFFFu32;
        for &b in bytes {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8; 4], data: &[u8]| {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc32(&body).to_be_bytes());
    };
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[16, 0, 0, 0, 0]);
    chunk(b"IHDR", &ihdr);
    chunk(b"IDAT", &[0x78, 0x9c, 0x63, 0, 0, 0, 1, 0, 1]);
    chunk(b"IEND", &[]);
    out
}

/// `EXIST`/`FORALL` expansion and learning's counting are bounded like grounding: a quantifier
/// over 1,000^3 bindings, one over 2^60, and a learner's 1,000^5 groundings are refused at
/// once, naming the formula and its place, instead of allocating gigabytes or running for
/// minutes.
#[test]
fn quantifiers_and_learning_are_refused_before_they_are_built() {
    let dir = TempDir::new("resources-quantifiers");
    let consts: Vec<String> = (0..1000).map(|i| format!("C{i}")).collect();
    let d = format!("d = {{{}}}\ns(d)\nr(d,d)\n", consts.join(","));
    let ex1 = dir.write(
        "ex1.mln",
        format!("{d}1.0 s(a) => EXIST b,c,e r(a,b) ^ r(b,c) ^ r(c,e)\n"),
    );
    let xs: Vec<String> = (0..60).map(|i| format!("x{i}")).collect();
    let rs: Vec<String> = xs.iter().map(|x| format!("R({x})")).collect();
    let ex2 = dir.write(
        "ex2.mln",
        format!(
            "t = {{A,B}}\nS(t)\nR(t)\n1 S(y) => EXIST {} ({})\n",
            xs.join(","),
            rs.join(" ^ ")
        ),
    );
    let chain = dir.write(
        "chain.mln",
        format!("{d}r(a,b) ^ r(b,c) ^ r(c,e) ^ r(e,f) => s(a)\n"),
    );
    let db = dir.write("t.db", "r(C1,C2)\ns(C1)\n");
    let path = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let (ex1, ex2, chain, db) = (path(&ex1), path(&ex2), path(&chain), path(&db));
    let out = path(&dir.path("out.mln"));

    let m = measure(&["infer", "-i", &ex1, "-q", "s"], &[]);
    refused(&m, "(at ", 80, "EXIST over 1000^3 bindings");
    assert!(
        m.stderr
            .contains("ex1.mln:4:1)`: expanding its quantifiers (EXIST b,c,e)")
            && m.stderr.contains(
                "3000000001 ground atom(s) per grounding, 3000000001000 over its 1000 grounding(s)"
            ),
        "{}",
        m.stderr
    );
    let m = measure(&["infer", "-i", &ex2, "-q", "S"], &[]);
    refused(
        &m,
        "ex2.mln:4:1)`: expanding its quantifiers (EXIST x0,x1,",
        80,
        "EXIST over 2^60",
    );
    assert!(
        m.stderr
            .contains("69175290276410818561 ground atom(s) per grounding"),
        "{}",
        m.stderr
    );
    // learnwts: the same guard and option name as infer.
    for model in [&chain, &ex1] {
        let m = measure(&["learnwts", "-i", model, "-t", &db, "-o", &out], &[]);
        refused(
            &m,
            "more than the limit of 20000000; raise it with --max-ground-clauses",
            80,
            "learnwts",
        );
        assert!(m.stderr.contains(".mln:4:1)"), "{}", m.stderr);
    }
    let m = measure(&["learnwts", "-i", &chain, "-t", &db, "-o", &out], &[]);
    assert!(
        m.stderr
            .contains("has 1000000000000000 groundings to count"),
        "{}",
        m.stderr
    );
    let m = measure(
        &[
            "learnwts",
            "-i",
            &chain,
            "-t",
            &db,
            "-o",
            &out,
            "--max-ground-clauses",
            "999999999999999",
        ],
        &[],
    );
    refused(
        &m,
        "more than the limit of 999999999999999",
        80,
        "learnwts, limit raised",
    );
    assert!(!std::path::Path::new(&out).exists());
}

/// `+x` expansion over 100,000 constants grounds (and learns) in linear time: trying each
/// reached atom against every expanded formula made 30,000 constants take 12 s and 100,000
/// run for minutes.
#[test]
fn per_constant_expansion_over_100000_constants_is_linear() {
    let dir = TempDir::new("resources-plus");
    let n: Vec<String> = (1..=100_000).map(|i| i.to_string()).collect();
    let model = dir.write(
        "plus.mln",
        format!("n = {{{}}}\nP(n)\nQ(n)\n1 P(+x) => Q(x)\n", n.join(",")),
    );
    let odd: Vec<String> = (1..=100_000)
        .step_by(2)
        .map(|i| format!("P({i})\n"))
        .collect();
    let db = dir.write("p.db", odd.concat());
    let (model, db) = (model.to_str().unwrap(), db.to_str().unwrap());
    let quick = ["-q", "Q", "--samples", "1", "--burn-in", "0", "-v"];
    for evidence in [&[][..], &["-e", db][..]] {
        let mut args = vec!["infer", "-i", model];
        args.extend_from_slice(evidence);
        args.extend_from_slice(&quick);
        let m = measure(&args, &[]);
        assert_eq!(m.code, 0, "{}", m.stderr);
        assert!(
            m.stderr
                .contains("100000 query atoms, network of 100000 atoms"),
            "{}",
            m.stderr
        );
        eprintln!(
            "+x over 100000, evidence {evidence:?}: peak {} MiB",
            m.peak_mib
        );
    }
    let out = dir.path("out.mln");
    let m = measure(
        &[
            "learnwts",
            "-i",
            model,
            "-t",
            db,
            "-o",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(m.code, 0, "{}", m.stderr);
    assert!(m.stderr.contains("learned 100000 weights"), "{}", m.stderr);
}

/// One formula of 100,000 conjuncts is read, checked, grounded and learned in linear time:
/// putting it in clausal form copied the growing clause once per literal (and compared every
/// pair of literals), so `check` ran past 600 s.
#[test]
fn a_formula_of_100000_conjuncts_is_linear() {
    let dir = TempDir::new("resources-conjuncts");
    let same = vec!["Smokes(x)"; 100_000].join(" ^ ");
    let model = dir.write(
        "same.mln",
        format!("Smokes(person)\nCancer(person)\n1 {same} => Cancer(x)\n"),
    );
    // Distinct literals: the duplicate test must not compare every pair either.
    let distinct: Vec<String> = (0..100_000).map(|i| format!("R(x, K{i})")).collect();
    let distinct = dir.write(
        "distinct.mln",
        format!(
            "R(person, thing)\nCancer(person)\n1 {} => Cancer(x)\n",
            distinct.join(" ^ ")
        ),
    );
    let db = dir.write("e.db", "Smokes(A)\nSmokes(B)\nCancer(A)\n");
    let (model, distinct, db) = (
        model.to_str().unwrap(),
        distinct.to_str().unwrap(),
        db.to_str().unwrap(),
    );
    for m in [model, distinct] {
        let r = measure(&["check", m], &[]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    let r = measure(
        &[
            "infer",
            "-i",
            model,
            "-e",
            db,
            "-q",
            "Cancer",
            "--samples",
            "10",
        ],
        &[],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stderr.contains("wrote 1 query atom"), "{}", r.stderr);
    let out = dir.path("out.mln");
    let r = measure(
        &[
            "learnwts",
            "-i",
            model,
            "-t",
            db,
            "-o",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
}

/// `-maxSeconds` holds with many chains on a network where one batch of sweeps of 1,024
/// chains takes far longer than the limit: making the chains, burn-in and sampling all stop
/// at it, and each cut is said (burn-in used to be cut short without a word).
#[test]
fn the_time_limit_holds_with_many_chains() {
    let dir = TempDir::new("resources-chains");
    let consts: Vec<String> = (0..3000).map(|i| format!("C{i}")).collect();
    let model = dir.write(
        "m.mln",
        format!(
            "t = {{{}}}\nP(t)\nQ(t)\n1 P(x) => Q(x)\n-0.5 Q(x)\nQ(x) => P(x).\n",
            consts.join(",")
        ),
    );
    let m = measure(
        &[
            "infer",
            "-i",
            model.to_str().unwrap(),
            "-q",
            "P,Q",
            "-numChains",
            "1024",
            "-maxSeconds",
            "1",
            "-burnMinSteps",
            "1000000",
            "-maxSteps",
            "1000000",
        ],
        &[],
    );
    assert_eq!(m.code, 0, "{}", m.stderr);
    for said in [
        "burn-in stopped at the --max-seconds limit (1 s) after ",
        "sampling stopped at the --max-seconds limit (1 s) after ",
    ] {
        assert!(m.stderr.contains(said), "{said:?} not in\n{}", m.stderr);
    }
    eprintln!(
        "1024 chains, 1 s limit: peak {} MiB\n{}",
        m.peak_mib, m.stderr
    );
}

/// Query atoms are bounded like ground formulas: `-q R` over three arguments of 1,000
/// constants names 10^9 atoms, which were all made (until memory ran out) when no formula
/// mentioned `R`. The formulas' own estimate is checked first, so its message (which names
/// more) wins where both apply.
#[test]
fn query_atoms_are_bounded_by_the_grounding_limit() {
    let dir = TempDir::new("resources-query");
    let consts: Vec<String> = (0..1000).map(|i| format!("C{i}")).collect();
    let model = dir.write(
        "m.mln",
        format!("d = {{{}}}\nR(d,d,d)\nS(d)\n1 S(x)\n", consts.join(",")),
    );
    let model = model.to_str().unwrap();
    let m = measure(&["infer", "-i", model, "-q", "R"], &[]);
    refused(
        &m,
        "the queries name 1000000000 ground atoms, more than the limit of 20000000; raise it with --max-ground-clauses",
        80,
        "query atoms",
    );
    // Raised past them, the limit is the user's: a partly ground query is within it.
    let m = measure(
        &[
            "infer",
            "-i",
            model,
            "-q",
            "R(C1, y, z)",
            "--samples",
            "1",
            "--burn-in",
            "0",
        ],
        &[],
    );
    assert_eq!(m.code, 0, "{}", m.stderr);
    // Where the formulas are too many as well, their message comes first.
    let m = measure(
        &[
            "infer",
            "-i",
            model,
            "-q",
            "R,S",
            "--max-ground-clauses",
            "10",
        ],
        &[],
    );
    refused(
        &m,
        "the ground network would have about 1000 ground formulas",
        80,
        "both",
    );
}

/// `eval --monte-carlo N` made all N splits before learning any: 10^8 runs over six scenes
/// ran out of memory. Runs are bounded: refused before any split is made.
#[test]
fn monte_carlo_runs_are_bounded() {
    let dir = TempDir::new("resources-runs");
    let model = dir.write(
        "c.mln",
        "object = {Cup, Plate}\nobject(item, object!)\nlong(item)\n1.0 long(x) ^ object(x, +o)\n",
    );
    std::fs::create_dir_all(dir.path("scenes")).unwrap();
    for i in 0..6 {
        dir.write(
            &format!("scenes/s{i}.db"),
            format!("long(I{i})\nobject(I{i}, Cup)\n"),
        );
    }
    let m = measure(
        &[
            "eval",
            "-i",
            model.to_str().unwrap(),
            "-t",
            dir.path("scenes").to_str().unwrap(),
            "-q",
            "object",
            "--monte-carlo",
            "100000000",
        ],
        &[],
    );
    refused(
        &m,
        "100000000 Monte Carlo runs is more than 10000",
        80,
        "Monte Carlo runs",
    );
}

/// `--max-seconds` holds for MAP too: MaxWalkSAT with endless tries and flips on a network
/// whose target cost no state reaches stopped only at the machine's patience.
#[test]
fn the_time_limit_holds_for_map() {
    let dir = TempDir::new("resources-map");
    let model = dir.write(
        "m.mln",
        "t = {A, B, C}\nP(t)\nQ(t)\n1 P(x) v Q(x)\n1 P(x) v !Q(x)\n1 !P(x) v Q(x)\n1 !P(x) v !Q(x)\n",
    );
    let m = measure(
        &[
            "infer",
            "-i",
            model.to_str().unwrap(),
            "-q",
            "P,Q",
            "-m",
            "-tries",
            "1000000000",
            "-mwsMaxSteps",
            "1000000000000",
            "-maxSeconds",
            "0.5",
        ],
        &[],
    );
    assert_eq!(m.code, 0, "{}", m.stderr);
    assert!(
        m.stderr
            .contains("the MAP search stopped at the --max-seconds limit (0.5 s) after "),
        "{}",
        m.stderr
    );
}
