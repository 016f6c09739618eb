// Force-included (-include) into the code fastddsgen 2.3.0 generates from idl/uavmec.idl, which it
// leaves unchanged: that version writes the out-of-class definitions of bounded-string members
// with an unqualified bound (fixed_string<kMaxNameLength> at global scope, outside module
// uavmec), which does not compile. A using-directive for the module makes those names visible.
#pragma once

namespace uavmec {}
using namespace uavmec;  // NOLINT: the generated code's bound names, see above
