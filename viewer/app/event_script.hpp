// Event scripts (`plasmaflow edit --events FILE`, and the window tests): input events aimed at
// named things on screen, and checks of what the editor then holds. One command per line:
//   frames N                      draw N frames
//   wait-idle                     until the evaluation is idle and its pictures are on screen
//   move TARGET                   the mouse to TARGET
//   click TARGET [right]          press and release there
//   drag TARGET TARGET [STEPS]    press at the first, move in STEPS frames (10) to the second, release
//   mark NAME                     start a timer; the next wait-idle stops it (--bench-report: marks_s)
//   mark-edit NAME                the same, started when the document next changes (an edit's latency)
//   key [ctrl+][shift+]NAME       press and release (a..z, 0..9, delete, enter, escape, tab, f1..f12)
//   type TEXT                     characters, as typed
//   screenshot FILE.png           the window as it is drawn now
//   picture NAME                  remember the shown picture (its checksum) as NAME
//   expect-picture-same NAME | expect-picture-differs NAME
//   expect-node ID | expect-no-node ID
//   expect-link FROM.PORT TO.KEY | expect-no-link FROM.PORT TO.KEY
//   expect-param NODE.KEY VALUE   (VALUE as JSON; "default" = not set in the graph)
//   expect-state NODE STATE       (computed, cached, failed, invalid, ...; "done" = computed or cached)
//   quit
// TARGET: "x,y" (window pixels), or a name the editor publishes: pin:NODE.PORT, node:ID,
// param:KEY (a parameter of the selected node), option:KEY=VALUE (in an open combo), menu:TYPE
// (in the open add-node menu), menu:filter, canvas, output, output:ID.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace pf::viewer {

struct ScriptCommand {
    int line = 0;
    std::string verb;
    std::vector<std::string> args;
    std::string rest;  // everything after the verb (type TEXT keeps its spaces)
};

// Throws std::runtime_error naming the file and line for an unknown verb or a missing argument.
std::vector<ScriptCommand> load_event_script(const std::filesystem::path& file);

}  // namespace pf::viewer
