//! Prints a generated benchmark world as TOML, to plan or inspect it alone:
//! `cargo run --release --example variant -- cross 8 2 > /tmp/cross-8.toml`
//! (families: `reach K`, `visit REGIONS K`, `team N K`, `cross N K`, `warehouse N K`, `lanes N`).
use smcplan::world::variants;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize| -> usize {
        args.get(i).and_then(|a| a.parse().ok()).unwrap_or_else(|| {
            eprintln!("usage: variant reach K | visit REGIONS K | team N K | cross N K | warehouse N K | lanes N");
            std::process::exit(2);
        })
    };
    let text = match args.first().map(String::as_str) {
        Some("reach") => variants::fig1_reach_avoid(num(1)),
        Some("visit") => variants::fig1_visit(num(1), num(2)),
        Some("team") => variants::fig1_team(num(1), num(2)),
        Some("cross") => variants::cross(num(1), num(2)),
        Some("warehouse") => variants::warehouse(num(1), num(2)),
        Some("lanes") => variants::lanes(num(1)),
        _ => {
            eprintln!("usage: variant reach K | visit REGIONS K | team N K | cross N K | warehouse N K | lanes N");
            std::process::exit(2);
        }
    };
    print!("{text}");
}
