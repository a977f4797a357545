//! `[tasks] player`: who picks the person's next task, and the replay's
//! choices, as the shipped web config has them.

use super::*;
use crate::world::tasks::Player;

fn web() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/tasks-web.toml")).unwrap()
}

fn player_line() -> &'static str {
    "player = \"web\"          # simulated (default) | web (needs --live) | replay"
}

fn with_player(line: &str) -> String {
    let text = web();
    assert!(text.contains(player_line()));
    text.replacen(player_line(), line, 1)
}

fn refused(text: &str, key: &str, reason: &str) {
    let e = err(text).to_string();
    assert!(e.contains(key) && e.contains(reason), "{e} lacks {key} / {reason}");
}

#[test]
fn players_parse_and_refuse_what_does_not_fit() {
    assert_eq!(ok(&web()).tasks.unwrap().player, Player::Web);
    assert_eq!(ok(&with_player("")).tasks.unwrap().player, Player::Simulated);
    let replay = ok(&with_player("player = \"replay\"\nchoices = [[1, 2], [40, 0], [41, 4]]"));
    assert_eq!(replay.tasks.unwrap().player, Player::Replay(vec![(1, 2), (40, 0), (41, 4)]));
    refused(&with_player("player = \"someone\""), "tasks.player", "unknown player \"someone\"");
    refused(&with_player("player = \"web\"\nchoices = [[1, 2]]"), "tasks.choices", "");
    refused(&with_player("player = \"replay\""), "tasks.choices", "a replay needs the person's choices");
    refused(&with_player("player = \"replay\"\nchoices = [[1, 5]]"), "tasks.choices[0]", "from 0 to 4");
    refused(&with_player("player = \"replay\"\nchoices = [[0, 1]]"), "tasks.choices[0]", "from 1 to");
    refused(&with_player("player = \"replay\"\nchoices = [[3, 1], [3, 2]]"), "tasks.choices[1]", "steps rise");
    refused(&with_player("player = \"replay\"\nchoices = [[3, 1, 2]]"), "tasks.choices[0]", "[step, task], got 3 numbers");
    refused(&with_player("player = \"replay\"\nchoices = [[3]]"), "tasks.choices[0]", "got 1 numbers");
}
