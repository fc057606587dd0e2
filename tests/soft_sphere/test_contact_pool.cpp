// The soft engine's contact pool (soft_sphere/contact_pool.hpp): slots taken and freed in the
// order a run's state depends on, the state a slot is given, and the checkpoint round trip.
#include "soft_sphere/contact_pool.hpp"

#include <doctest/doctest.h>

#include <string>

TEST_SUITE_BEGIN("unit/soft_sphere/contact_pool");

using namespace millsim;
using namespace millsim::soft;

namespace {
ContactState with_overlap(double delta) {
  ContactState c;
  c.delta = c.delta_max = delta;
  return c;
}
}  // namespace

TEST_CASE("contact pool: the slot freed last is taken first, a new slot only when none is free") {
  ContactPool pool;
  CHECK(pool.acquire(with_overlap(1e-6)) == 0);
  CHECK(pool.acquire(with_overlap(2e-6)) == 1);
  CHECK(pool.acquire(with_overlap(3e-6)) == 2);
  pool.release(1);
  pool.release(0);
  CHECK_FALSE(pool[0].live);
  CHECK_FALSE(pool[1].live);
  CHECK(pool[2].live);
  const std::int32_t again = pool.acquire(with_overlap(4e-6));
  CHECK(again == 0);  // freed last
  CHECK(pool[0].live);
  CHECK(pool[0].delta == 4e-6);  // the new contact's state, nothing of the old one
  CHECK(pool.acquire(with_overlap(5e-6)) == 1);
  CHECK(pool.size() == 3);  // no slot made while one was free
  CHECK(pool.acquire(with_overlap(6e-6)) == 3);
  CHECK(pool.size() == 4);
  CHECK(pool.valid_reference(-1));
  CHECK(pool.valid_reference(3));
  CHECK_FALSE(pool.valid_reference(4));
  CHECK_FALSE(pool.valid_reference(-2));
}

TEST_CASE("contact pool: a checkpoint keeps the slots and the free list, and a damaged free list is refused") {
  ContactPool pool;
  for (int k = 0; k < 5; ++k) pool.acquire(with_overlap(1e-6 * (k + 1)));
  pool.release(3);
  pool.release(1);
  StateWriter out;
  pool.save(out);
  ContactPool back;
  {
    StateReader in(out.bytes());
    back.load(in);
    CHECK(in.at_end());
  }
  REQUIRE(back.size() == 5);
  for (std::int32_t s = 0; s < 5; ++s) {
    CHECK(back[s].live == pool[s].live);
    CHECK(back[s].delta == pool[s].delta);
  }
  CHECK(back.acquire(with_overlap(7e-6)) == 1);  // the same order of reuse as the pool saved
  CHECK(back.acquire(with_overlap(8e-6)) == 3);

  StateWriter bad;
  bad.put(std::vector<ContactState>(2));
  bad.put(std::vector<std::int32_t>{0, 2});  // slot 2 of a pool of 2
  StateReader in(bad.bytes());
  ContactPool damaged;
  CHECK_THROWS_WITH_AS(damaged.load(in), doctest::Contains("free list is out of range"), std::runtime_error);
}
