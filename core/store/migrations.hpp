// The store's schema history: migration N takes the database from user_version N-1 to N.
// Never edit a released migration; append a new one.
#pragma once
#include <string_view>
#include <vector>

namespace startle::store {

const std::vector<std::string_view>& migrations();

}  // namespace startle::store
