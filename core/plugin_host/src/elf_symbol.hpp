// Reads the bytes of an exported data symbol from an ELF shared object without loading it,
// so the estimator loader can check a plugin's ABI version before any of the plugin's code
// (static initialisers included) runs. libcamera's IPA module loader does the same.
#pragma once

#include <filesystem>
#include <string_view>
#include <vector>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::plugin_host {

// The st_size bytes of the defined STT_OBJECT symbol `name` in the file's .dynsym, as stored
// in the file (relocations are not applied: read plain data only). Only ELF files of this
// process's word size and byte order are read (no other could be dlopen'ed). Errors:
// not_found (no such symbol), protocol (not an ELF file, or a header or table pointing out of
// the file), unsupported (another ELF class or byte order), io (open/mmap, with errno).
[[nodiscard]] hal::Result<std::vector<unsigned char>> read_elf_symbol(
    const std::filesystem::path& file, std::string_view name);

}  // namespace swarmloc::plugin_host
