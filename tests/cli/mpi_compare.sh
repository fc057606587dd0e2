#!/usr/bin/env bash
# The MPI compare (2 ranks) gives the same cells.csv as the single-machine compare.
. "$(dirname "$0")/common.sh"
millsim=$1
millsim_mpi=$2
out=$3/mpi
rm -rf "$out" && mkdir -p "$out"
cat > "$out/tiny.toml" <<TOML
[study]
name = "tiny_mpi"
engines = ["event"]
diameters_mm = [4.76, 9.52]
total_masses_g = [12.5, 25.0]
duration_s = 0.05
warmup_s = 0.01
[[study.reading]]
name = "horizontal"
scene = "$src/configs/spex8000.toml"
TOML
"$millsim" compare "$out/tiny.toml" -o "$out/single" --quiet --no-plots > /dev/null
# Under ASan, OpenMPI's own runtime allocations (libmpi, freed by no one at MPI_Finalize) read
# as leaks; they are not millsim's, so leak detection is off for the MPI ranks only.
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mpirun -np 2 "$millsim_mpi" compare "$out/tiny.toml" -o "$out/mpi" --quiet --no-plots > /dev/null
diff "$out/single/cells.csv" "$out/mpi/cells.csv"
echo "mpi compare (2 ranks) = single machine: ok"
