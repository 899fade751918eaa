// ELF layout: System V ABI, "Object Files" chapter (the ELF header, section header table,
// SHT_DYNSYM symbol table and its SHT_STRTAB string table linked through sh_link).
#include "elf_symbol.hpp"

#include <elf.h>
#include <fcntl.h>
#include <link.h>  // ElfW(): the Elf32_/Elf64_ types of this process
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstring>
#include <optional>
#include <span>

#include <fmt/format.h>

namespace swarmloc::plugin_host {

namespace {

using hal::ErrorKind;
using Bytes = std::span<const unsigned char>;

// Copies a T out of the file at offset (headers in a hostile file need not be aligned).
template <class T>
std::optional<T> load(Bytes file, std::uint64_t offset) {
  if (offset > file.size() || file.size() - offset < sizeof(T)) return std::nullopt;
  T v;
  std::memcpy(&v, file.data() + offset, sizeof(T));
  return v;
}

// The bytes [offset, offset + size) of the file, if they are all in it.
std::optional<Bytes> slice(Bytes file, std::uint64_t offset, std::uint64_t size) {
  if (offset > file.size() || file.size() - offset < size) return std::nullopt;
  return file.subspan(offset, size);
}

hal::Error malformed(std::string_view what) {
  return hal::make_error(ErrorKind::protocol, fmt::format("malformed ELF file: {}", what));
}

hal::Result<std::vector<ElfW(Shdr)>> section_headers(Bytes file) {
  const auto eh = load<ElfW(Ehdr)>(file, 0);
  if (!eh || std::memcmp(eh->e_ident, ELFMAG, SELFMAG) != 0)
    return hal::make_error(ErrorKind::protocol, "not an ELF file");
  constexpr unsigned char kClass = sizeof(void*) == 8 ? ELFCLASS64 : ELFCLASS32;
  constexpr unsigned char kData =
      std::endian::native == std::endian::little ? ELFDATA2LSB : ELFDATA2MSB;
  if (eh->e_ident[EI_CLASS] != kClass || eh->e_ident[EI_DATA] != kData)
    return hal::make_error(ErrorKind::unsupported,
                           "an ELF file of another word size or byte order than this program");
  if (eh->e_shnum == 0 || eh->e_shentsize != sizeof(ElfW(Shdr)))
    return malformed("no section header table");
  std::vector<ElfW(Shdr)> sections;
  for (std::uint64_t i = 0; i < eh->e_shnum; ++i) {
    const auto sh = load<ElfW(Shdr)>(file, eh->e_shoff + i * sizeof(ElfW(Shdr)));
    if (!sh) return malformed("section header table past the end of the file");
    sections.push_back(*sh);
  }
  return sections;
}

// The symbol's bytes, found through the section that holds it.
hal::Result<std::vector<unsigned char>> symbol_bytes(Bytes file,
                                                     const std::vector<ElfW(Shdr)>& sections,
                                                     const ElfW(Sym) & sym) {
  if (sym.st_shndx >= sections.size()) return malformed("symbol in a nonexistent section");
  const auto& sec = sections[sym.st_shndx];
  if (sec.sh_type == SHT_NOBITS)
    return hal::make_error(ErrorKind::protocol, "symbol is not initialised data (in .bss)");
  if (sym.st_value < sec.sh_addr || sym.st_value - sec.sh_addr > sec.sh_size ||
      sec.sh_size - (sym.st_value - sec.sh_addr) < sym.st_size)
    return malformed("symbol outside its section");
  const auto bytes = slice(file, sec.sh_offset + (sym.st_value - sec.sh_addr), sym.st_size);
  if (!bytes) return malformed("symbol past the end of the file");
  return std::vector<unsigned char>(bytes->begin(), bytes->end());
}

hal::Result<std::vector<unsigned char>> find_symbol(Bytes file, std::string_view name) {
  SWARMLOC_TRY_ASSIGN(const auto sections, section_headers(file));
  for (const auto& symtab : sections) {
    if (symtab.sh_type != SHT_DYNSYM) continue;
    if (symtab.sh_link >= sections.size()) return malformed("symbol table without strings");
    const auto strings =
        slice(file, sections[symtab.sh_link].sh_offset, sections[symtab.sh_link].sh_size);
    if (!strings) return malformed("string table past the end of the file");
    for (std::uint64_t i = 0; i < symtab.sh_size / sizeof(ElfW(Sym)); ++i) {
      const auto sym = load<ElfW(Sym)>(file, symtab.sh_offset + i * sizeof(ElfW(Sym)));
      if (!sym) return malformed("symbol table past the end of the file");
      if (sym->st_name >= strings->size() || sym->st_shndx == SHN_UNDEF) continue;
      const auto* begin = reinterpret_cast<const char*>(strings->data()) + sym->st_name;
      const std::string_view sym_name{begin, strnlen(begin, strings->size() - sym->st_name)};
      if (sym_name != name) continue;
      if ((sym->st_info & 0xf) != STT_OBJECT)
        return hal::make_error(ErrorKind::protocol,
                               fmt::format("symbol {} is not a data object", name));
      return symbol_bytes(file, sections, *sym);
    }
  }
  return hal::make_error(ErrorKind::not_found, fmt::format("no exported symbol {}", name));
}

}  // namespace

hal::Result<std::vector<unsigned char>> read_elf_symbol(const std::filesystem::path& file,
                                                        std::string_view name) {
  const std::string where = file.string();
  const int fd = ::open(where.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return hal::errno_error("open " + where, errno);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    return hal::errno_error("stat " + where, err);
  }
  const auto size = static_cast<std::size_t>(st.st_size);
  if (size == 0) {
    ::close(fd);
    return hal::make_error(ErrorKind::protocol, "not an ELF file (empty)");
  }
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  const int err = errno;
  ::close(fd);  // the mapping keeps the file
  if (map == MAP_FAILED) return hal::errno_error("mmap " + where, err);
  auto r = find_symbol(Bytes{static_cast<const unsigned char*>(map), size}, name);
  ::munmap(map, size);
  return r;
}

}  // namespace swarmloc::plugin_host
